#include "cli/input.hpp"

#include <filesystem>
#include <iostream>
#include <iterator>

#include "common/error.hpp"
#include "common/json.hpp"
#include "studies/json_io.hpp"
#include "studies/json_path.hpp"

namespace vdvp::cli {
namespace {

// Inside a document inlined from `file`, the references it holds are relative to `file`: make
// the ones the readers know absolute so they still resolve once moved into another document.
void absolutize_refs(nlohmann::json& j, const std::string& file) {
  if (!j.is_object()) return;
  auto fix = [&](nlohmann::json& v) {
    if (v.is_string()) v = studies::resolve_path(v.get<std::string>(), file);
  };
  for (const char* k : {"pump", "base_case", "area_file"})
    if (j.contains(k)) fix(j[k]);
  if (j.contains("adjustment") && j["adjustment"].is_object())
    for (const char* k : {"spring", "leakage"})
      if (j["adjustment"].contains(k)) fix(j["adjustment"][k]);
}

}  // namespace

void add_set_option(CLI::App& sub, std::vector<std::string>& sets) {
  sub.add_option("--set", sets,
                 "override a value before validation, e.g. --set operating_point.speed_rpm=3000 "
                 "(dotted path; array elements by index; value parsed as JSON, else a string; "
                 "repeatable)")
      ->take_all()
      ->allow_extra_args(false);
}

InputDocument read_input(const std::string& file, const std::string& what) {
  InputDocument d;
  if (file == "-") {
    const std::string text{std::istreambuf_iterator<char>(std::cin),
                           std::istreambuf_iterator<char>()};
    d.where = d.ref_file = "<stdin>";
    d.json = parse_json_text(text, d.where);
  } else {
    d.where = d.ref_file = file;
    d.base_dir = std::filesystem::path(file).parent_path().string();
    d.json = read_json_file(file, what);
  }
  return d;
}

void apply_override(InputDocument& doc, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment, "expected dotted.path=value");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  const std::string where = "--set " + path;
  nlohmann::json value;
  try {
    value = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    value = text;  // not JSON: a string, so --set name=foo needs no quotes
  }
  const std::vector<std::string> seg = studies::split_dotted_path(path);
  nlohmann::json* node = &doc.json;
  std::string ref_file = doc.ref_file, at;
  for (size_t i = 0; i < seg.size(); ++i) {
    const std::string& s = seg[i];
    if (s.empty()) throw InputError(where, "empty segment in the path");
    if (node->is_string() && i > 0) {
      // A file reference on the way (a case's pump, a study's base_case): inline it.
      const std::string f = studies::resolve_path(node->get<std::string>(), ref_file);
      nlohmann::json inlined = read_json_file(f, "file named by " + at);
      absolutize_refs(inlined, f);
      *node = std::move(inlined);
      ref_file = f;
    }
    const bool last = i + 1 == seg.size();
    if (node->is_array()) {
      if (!studies::is_array_index(s))
        throw InputError(where, (at.empty() ? "the document" : at) +
                                    " is an array: address its elements by index, not \"" + s +
                                    "\"");
      const size_t k = std::stoul(s);
      if (k >= node->size())
        throw InputError(where, "index " + s + " out of range: " + at + " has " +
                                    std::to_string(node->size()) + " elements");
      node = &(*node)[k];
    } else if (node->is_object()) {
      if (!node->contains(s)) {
        doc.created.push_back(path);
        (*node)[s] = last ? nlohmann::json() : nlohmann::json::object();
      }
      node = &(*node)[s];
    } else {
      throw InputError(where, (at.empty() ? "the document" : at) + " is " + node->dump() +
                                  ", not an object: it has no key \"" + s + "\"");
    }
    at += (at.empty() ? "" : ".") + s;
  }
  *node = std::move(value);
}

void apply_overrides(InputDocument& doc, const std::vector<std::string>& sets) {
  for (const auto& s : sets) apply_override(doc, s);
}

void validate_with_overrides(const InputDocument& doc, const std::function<void()>& validate) {
  try {
    validate();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const std::string& p : doc.created) {
      const std::string leaf = p.substr(p.rfind('.') + 1);
      if (msg.find(leaf) != std::string::npos)
        throw InputError("--set " + p, "no such key in " + doc.where + " (" + msg + ")");
    }
    throw;
  }
}

}  // namespace vdvp::cli
