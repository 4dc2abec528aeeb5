#pragma once
// Strict reading of JSON inputs: every accessor names the file and key path on failure, and
// unknown keys are refused so a misspelling is never silently ignored.
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace vdvp {

// Parses JSON text strictly; `where` (a file name) starts every message. Throws InputError with
// what() = "<where>:<line>:<col>: malformed JSON at line <line>, column <col>: <reason>" (the
// position of the last character read, i.e. the end of the offending token), or
// "<where>: duplicate key \"k\" in a.b" (or "at top level") for a key given twice in one object.
nlohmann::json parse_json_text(const std::string& text, const std::string& where);
// Reads and parses a JSON file as parse_json_text does; "<path>: cannot open <what> (<reason>)"
// when it cannot be read. Every JSON input of the project goes through this.
nlohmann::json read_json_file(const std::string& path, const std::string& what);

class JsonReader {
 public:
  // `where` is "file: key.path" style context, `j` the object at that path.
  JsonReader(const nlohmann::json& j, std::string where);

  const nlohmann::json& raw() const { return j_; }
  const std::string& where() const { return where_; }
  bool has(const char* key) const;
  // Refuses keys outside `allowed` (suggests the closest allowed key).
  void only(std::initializer_list<const char*> allowed) const;

  double number(const char* key) const;
  double number(const char* key, double fallback) const;
  // Numbers with a closed range check [lo, hi]; message states the range and unit in the key.
  double number_in(const char* key, double lo, double hi) const;
  double number_in(const char* key, double lo, double hi, double fallback) const;
  int integer(const char* key, int lo, int hi, int fallback) const;
  bool boolean(const char* key, bool fallback) const;
  std::string string(const char* key) const;
  std::string string(const char* key, const std::string& fallback) const;
  std::vector<double> numbers(const char* key) const;
  JsonReader object(const char* key) const;
  // An array of objects, each element a reader whose where() is "...key[i]".
  std::vector<JsonReader> objects(const char* key) const;
  std::string path(const char* key) const;  // where + "." + key, for messages

 private:
  const nlohmann::json& at(const char* key) const;
  const nlohmann::json& j_;
  std::string where_;
};

}  // namespace vdvp
