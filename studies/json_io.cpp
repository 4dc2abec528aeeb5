#include "studies/json_io.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "common/error.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

// 1-based line and column of the byte at 1-based offset `byte` (nlohmann's parse_error::byte).
std::string line_col(const std::string& text, size_t byte) {
  const size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  size_t line = 1, line_start = 0;
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return std::to_string(line) + ":" + std::to_string(end - line_start + 1);
}

// nlohmann's what() is "[json.exception.parse_error.101] parse error at line L, column C: why";
// keep only "why" since the location is reported in our own file:line:col form.
std::string parse_reason(const std::string& what) {
  const size_t column = what.find("column ");
  if (column != std::string::npos) {
    const size_t colon = what.find(": ", column);
    if (colon != std::string::npos) return what.substr(colon + 2);
  }
  return what;
}

// One open object or array while parsing, for duplicate-key detection and messages.
struct Frame {
  bool is_object = false;
  std::string name;  // where this container sits, e.g. "design" or "factors[]"
  std::set<std::string> keys;
  std::string last_key;
};

std::string join_keys(const std::set<std::string>& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

}  // namespace

json load_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();

  std::vector<Frame> stack;
  auto child_name = [&stack]() -> std::string {
    if (stack.empty()) return "";
    const Frame& parent = stack.back();
    if (!parent.is_object) return parent.name + "[]";
    return parent.name.empty() ? parent.last_key : parent.name + "." + parent.last_key;
  };
  json::parser_callback_t check = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        stack.push_back({true, child_name(), {}, {}});
        break;
      case json::parse_event_t::array_start:
        stack.push_back({false, child_name(), {}, {}});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        stack.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& f = stack.back();
        const auto key = parsed.get<std::string>();
        if (!f.keys.insert(key).second) {
          throw InputError(path, "duplicate key \"" + key + "\"" +
                                     (f.name.empty() ? " at top level" : " in " + f.name));
        }
        f.last_key = key;
        break;
      }
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  try {
    return json::parse(text, check);
  } catch (const json::parse_error& e) {
    throw InputError(path + ":" + line_col(text, e.byte), parse_reason(e.what()));
  }
}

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
  if (pump.is_string()) {
    const std::string pump_path = resolve_path(pump.get<std::string>(), file);
    out["pump"] = load_json_file(pump_path);
    if (!out["pump"].is_object()) throw InputError(pump_path, "a pump file must hold an object");
  } else if (pump.is_object()) {
    out["pump"] = pump;
  } else {
    throw InputError(file, "\"pump\" must be a file name (string) or an object");
  }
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
    const json loaded = load_json_file(path);
    if (!loaded.is_object()) throw InputError(path, "a case file must hold a JSON object");
    return resolve_case_object(loaded, path);
  }
  if (case_or_ref.is_object()) return resolve_case_object(case_or_ref, referring_file);
  throw InputError(referring_file, "a case must be a file name (string) or an object");
}

}  // namespace vdvp::studies
