#pragma once
// Reading a command's JSON input the same way everywhere: a file or "-" for stdin, then the
// `--set dotted.path=value` overrides applied to the document before it is validated, so an
// override is part of the resolved case (and of its case key).
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace vdvp::cli {

struct InputDocument {
  nlohmann::json json;
  std::string where;     // for messages: the file, or "<stdin>"
  std::string ref_file;  // relative references resolve from this file's directory
  std::string base_dir;  // that directory ("" = the working directory)
  // Overridden paths that did not exist in the document (created by --set).
  std::vector<std::string> created;
};

// Adds the repeatable --set option to `sub`.
void add_set_option(CLI::App& sub, std::vector<std::string>& sets);

// Reads `file` ("-" = standard input) as JSON (`what` names it in messages: "case file").
InputDocument read_input(const std::string& file, const std::string& what);

// Applies one "a.b.c=value" to doc.json. The value is parsed as JSON, else taken as a string.
// Array elements are addressed by index (factors.0.max). A string on the way that names a JSON
// file (a case's "pump", a study's "base_case") is inlined first, its own relative references
// made absolute. A path through a non-object, or an index out of range, is an InputError
// naming "--set <path>". A missing key is created and recorded in doc.created.
void apply_override(InputDocument& doc, const std::string& assignment);
void apply_overrides(InputDocument& doc, const std::vector<std::string>& sets);

// Runs `validate` on the document; when it refuses it and an override created a key, the
// message names the override ("--set <path>: no such key in <file>: <reason>").
void validate_with_overrides(const InputDocument& doc, const std::function<void()>& validate);

}  // namespace vdvp::cli
