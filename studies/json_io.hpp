#pragma once
// Resolving the user's JSON inputs (files are read by vdvp::read_json_file, common/json.hpp, so
// a file gives the same message whichever command reads it): file references ("pump", "base_case",
// CSV point files) resolve relative to the file that names them, so a study directory can be moved
// as a whole.
#include <nlohmann/json.hpp>
#include <string>

namespace vdvp::studies {

// `ref` as written in `referring_file`: absolute paths stay, relative ones are taken from the
// referring file's directory. Lexically normalised; the file need not exist.
std::string resolve_path(const std::string& ref, const std::string& referring_file);

// A case is an object {"pump": PATH | {...}, "operating_point": {...}, "model": {...}?,
// "label": "..."?, "name": "..."?, "note": "..."?} or a string naming a file holding one.
// Returns the case with the pump inlined: keys "pump" (object), "operating_point" (object),
// "model" (object, only if given), "label" (only if given) and, when the pump names files
// (area_file, a spring or leakage file), "files_sha256": {JSON pointer of the name in the case,
// e.g. "/pump/area_file": SHA-256 hex of the file's bytes}; those names are made absolute against
// the directory of the file that names them (the pump file, or `referring_file` for an inline
// pump), as engine::parse_case resolves them in `vdvp simulate`. "name" and "note" describe the
// file, not the point, and are dropped so they do not change the case key. The content of pump,
// operating_point and model is not interpreted here (engine::parse_case does that).
nlohmann::json resolve_case(const nlohmann::json& case_or_ref, const std::string& referring_file);

}  // namespace vdvp::studies
