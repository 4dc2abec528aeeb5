#pragma once
// The physical ranges of the numbers a case or pump file holds, in one table: the case and pump
// readers take their ranges from it, and a study checks its factor values against it before it
// expands a design (studies/study.cpp), so a typo is refused with the same range either way.
// Values outside these ranges cannot describe a vane pump of any size this model is meant for,
// or can only fail in the solver (a zero control-chamber arm, a 1e300 mm^2 groove).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/json.hpp"

namespace vdvp::engine {

struct InputRange {
  std::string_view path;   // key path in a case: "operating_point.p_out_bar",
                           // "pump.ports.relief_grooves.*.area_mm2" ('*' is any array index)
  double lo = 0, hi = 0;   // closed range, in the key's unit
  bool magnitude = false;  // the range bounds |value| (either sign is allowed, zero is not)
  std::string_view why;    // the reason, for messages
};

// Every ranged key, operating point first.
const std::vector<InputRange>& input_ranges();

// The entry for `case_path` (array indices as numbers or '*'), or nullptr.
const InputRange* find_input_range(std::string_view case_path);

// "" if `x` is in range, else "value X is out of range: expected LO <= value <= HI (why)".
std::string range_error(const InputRange& range, double x);

// A number read from `r` at `key`, checked against the entry `case_path` (which must exist in
// the table); InputError naming r.path(key) and the range when outside.
double ranged_number(const JsonReader& r, const char* key, std::string_view case_path);
double ranged_number(const JsonReader& r, const char* key, std::string_view case_path,
                     double fallback);

}  // namespace vdvp::engine
