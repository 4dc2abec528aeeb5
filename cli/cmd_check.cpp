// vdvp check FILE: validate a case, pump, study or duty cycle exactly as the commands that read
// it do, and print its resolved form as JSON (overrides applied, the pump inlined, the case key).
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/input.hpp"
#include "common/error.hpp"
#include "common/units.hpp"
#include "control/duty_cycle.hpp"
#include "control/io/duty_cycle_io.hpp"
#include "engine/io/case_io.hpp"
#include "engine/io/pump_io.hpp"
#include "engine/pump_summary.hpp"
#include "studies/canonical.hpp"
#include "studies/duty_evaluator.hpp"
#include "studies/evaluate.hpp"
#include "studies/json_io.hpp"
#include "studies/study.hpp"

namespace vdvp::cli {
namespace {

struct CheckArgs {
  std::string file, kind = "auto";
  std::vector<std::string> sets;
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The kind from the content: the key each schema requires.
std::string detect_kind(const InputDocument& d) {
  const auto& j = d.json;
  if (!j.is_object())
    throw InputError(d.where, "expected a JSON object (a case, pump or study), got " +
                                  std::string(j.type_name()));
  if (j.contains("factors") || j.contains("design") || j.contains("base_case") ||
      j.contains("base_duty"))
    return "study";
  if (j.contains("operating_point")) return "case";
  if (j.contains("geometry")) return "pump";
  if (j.contains("columns") || j.contains("events") || j.contains("limits")) return "cycle";
  throw InputError(d.where,
                   "cannot tell the kind: a study has \"factors\", a case \"operating_point\", a "
                   "pump \"geometry\", a cycle sidecar \"columns\"; give --kind");
}

nlohmann::json check_case(const InputDocument& d) {
  validate_with_overrides(d, [&] { engine::parse_case(d.json, d.where, d.base_dir); });
  const nlohmann::json resolved = studies::resolve_case(d.json, d.ref_file);
  return {{"kind", "case"},
          {"file", d.where},
          {"model_version", studies::model_version()},
          {"case_key", studies::case_key(resolved, studies::model_version())},
          {"resolved", resolved}};
}

nlohmann::json check_pump(const InputDocument& d) {
  engine::Pump p;
  validate_with_overrides(d, [&] { p = engine::parse_pump(d.json, d.where, d.base_dir); });
  const engine::PumpSummary s = engine::summarize(p, 20);
  return {{"kind", "pump"},
          {"file", d.where},
          {"name", p.name},
          {"n_dc", p.geometry.n_dc()},
          {"displacement_cc_per_rev", units::m3_to_cc(s.displacement)},
          {"resolved", d.json}};
}

nlohmann::json check_study(const InputDocument& d) {
  studies::Study st;
  validate_with_overrides(d, [&] { st = studies::parse_study(d.json, d.ref_file); });
  const bool duty = st.kind == studies::StudyKind::duty;
  const std::string mv = duty ? studies::duty_model_version() : studies::model_version();
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : st.points) {
    nlohmann::json f = nlohmann::json::object();
    for (const auto& [k, v] : p.factors) f[k] = v;
    points.push_back(
        {{"index", p.index}, {"factors", f}, {"case_key", studies::case_key(p.resolved_case, mv)}});
  }
  return {{"kind", "study"},
          {"file", d.where},
          {"name", st.name},
          {"study_kind", duty ? "duty" : "engine"},
          {"model_version", mv},
          {"factor_columns", st.factor_columns},
          {"n_points", st.points.size()},
          {"points", points},
          {"resolved", d.json}};
}

nlohmann::json check_cycle(const std::string& file) {
  if (file == "-")
    throw InputError("<stdin>", "a duty cycle is a CSV with a sidecar: give its file");
  std::string csv = file;
  if (ends_with(file, ".json")) csv = file.substr(0, file.size() - 5) + ".csv";
  const control::DutyCycle c = control::read_duty_cycle(csv);
  nlohmann::json cols = nlohmann::json::array();
  for (int i = 0; i < control::kColumnCount; ++i) {
    const auto col = static_cast<control::Column>(i);
    if (c.has(col)) cols.push_back(control::column_key(col));
  }
  return {{"kind", "cycle"},
          {"file", csv},
          {"sidecar", control::sidecar_path(csv)},
          {"name", c.meta.name},
          {"samples", c.t.size()},
          {"t_begin_s", c.t_begin()},
          {"t_end_s", c.t_end()},
          {"columns", cols},
          {"events", c.events.size()},
          {"segments", c.segments.size()}};
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<CheckArgs>();
  sub.add_option("FILE", a->file,
                 "case, pump or study JSON (- reads stdin), or a duty cycle CSV (or its sidecar)")
      ->required();
  sub.add_option("--kind", a->kind, "what FILE is; auto detects it from the content")
      ->check(CLI::IsMember({"auto", "case", "pump", "study", "cycle"}))
      ->capture_default_str();
  add_set_option(sub, a->sets);
  return [a]() {
    std::string kind = a->kind;
    if (kind == "auto" && ends_with(a->file, ".csv")) kind = "cycle";
    if (kind == "cycle") {
      if (!a->sets.empty()) throw InputError("--set", "a duty cycle takes no overrides");
      std::cout << check_cycle(a->file).dump(2) << "\n";
      return 0;
    }
    InputDocument doc = read_input(a->file, "input file");
    if (kind == "auto") kind = detect_kind(doc);
    if (kind == "cycle") {
      std::cout << check_cycle(a->file).dump(2) << "\n";
      return 0;
    }
    apply_overrides(doc, a->sets);
    const nlohmann::json out = kind == "case"   ? check_case(doc)
                               : kind == "pump" ? check_pump(doc)
                                                : check_study(doc);
    std::cout << out.dump(2) << "\n";
    return 0;
  };
}

const Registrar reg{{"check", setup,
                     "validate a case, pump, study or duty cycle and print its resolved form "
                     "(JSON); exit 2 naming the file and key when it is bad"}};

}  // namespace
}  // namespace vdvp::cli
