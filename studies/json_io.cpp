#include "studies/json_io.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/json.hpp"
#include "engine/io/named_files.hpp"
#include "studies/canonical.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

std::string join_keys(const std::set<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// SHA-256 of the file's bytes; `where` names the key that names it.
std::string file_sha256(const std::string& path, const std::string& where) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where, "cannot open " + path + " (" + std::strerror(errno) + ")");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw InputError(where, "cannot read " + path);
  return sha256_hex(bytes.str());
}

}  // namespace

std::string resolve_path(const std::string& ref, const std::string& referring_file) {
  namespace fs = std::filesystem;
  const fs::path p(ref);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(referring_file).parent_path() / p).lexically_normal().string();
}

namespace {

json resolve_case_object(const json& c, const std::string& file) {
  // The same top-level keys engine::parse_case accepts, so a case valid for `vdvp simulate`
  // is valid as a base case and vice versa.
  static const std::set<std::string> kAllowed = {
      "pump", "operating_point", "model", "label", "name", "note"};
  for (const auto& [key, value] : c.items()) {
    if (!kAllowed.count(key)) {
      throw InputError(file,
                       "unknown key \"" + key + "\" in case; allowed: " + join_keys(kAllowed));
    }
  }
  if (!c.contains("pump")) throw InputError(file, "case has no \"pump\" (a file name or object)");
  if (!c.contains("operating_point")) throw InputError(file, "case has no \"operating_point\"");

  json out = json::object();
  const json& pump = c["pump"];
  std::string pump_file = file;  // the file whose directory the pump's own file names start from
  if (pump.is_string()) {
    pump_file = resolve_path(pump.get<std::string>(), file);
    out["pump"] = read_json_file(pump_file, "pump file");
    if (!out["pump"].is_object()) throw InputError(pump_file, "a pump file must hold an object");
  } else if (pump.is_object()) {
    out["pump"] = pump;
  } else {
    throw InputError(file, "\"pump\" must be a file name (string) or an object");
  }
  // Files the pump names resolve against the file that names it (as in `vdvp simulate`), not
  // against the working directory of whoever runs the case later; their content is hashed so an
  // edited or swapped file changes the case key (canonical.hpp case_key).
  out["pump"] = engine::pump_with_absolute_files(
      out["pump"], std::filesystem::path(pump_file).parent_path().string());
  json hashes = json::object();
  for (const engine::NamedFile& f : engine::pump_named_files(out["pump"]))
    hashes["/pump" + f.pointer] =
        file_sha256(f.path, pump.is_string() ? pump_file + ": " + f.key : file + ": pump." + f.key);
  if (!hashes.empty()) out["files_sha256"] = std::move(hashes);
  if (!c["operating_point"].is_object()) {
    throw InputError(file, "\"operating_point\" must be an object");
  }
  out["operating_point"] = c["operating_point"];
  if (c.contains("model")) {
    if (!c["model"].is_object()) throw InputError(file, "\"model\" must be an object");
    out["model"] = c["model"];
  }
  if (c.contains("label")) {
    if (!c["label"].is_string()) throw InputError(file, "\"label\" must be a string");
    out["label"] = c["label"];
  }
  for (const char* doc : {"name", "note"}) {
    if (c.contains(doc) && !c[doc].is_string()) {
      throw InputError(file, std::string("\"") + doc + "\" must be a string");
    }
  }
  return out;
}

}  // namespace

json resolve_case(const json& case_or_ref, const std::string& referring_file) {
  if (case_or_ref.is_string()) {
    const std::string path = resolve_path(case_or_ref.get<std::string>(), referring_file);
    const json loaded = read_json_file(path, "case file");
    if (!loaded.is_object()) throw InputError(path, "a case file must hold a JSON object");
    return resolve_case_object(loaded, path);
  }
  if (case_or_ref.is_object()) return resolve_case_object(case_or_ref, referring_file);
  throw InputError(referring_file, "a case must be a file name (string) or an object");
}

}  // namespace vdvp::studies
