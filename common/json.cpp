#include "common/json.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "common/error.hpp"

namespace vdvp {

namespace {

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string type_name(const nlohmann::json& v) { return v.type_name(); }

// 1-based line and column of the byte at 1-based offset `byte` (nlohmann's parse_error::byte).
std::pair<size_t, size_t> line_col(const std::string& text, size_t byte) {
  const size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  size_t line = 1, line_start = 0;
  for (size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return {line, end - line_start + 1};
}

// nlohmann's what() is "[json.exception.parse_error.101] parse error at line L, column C:
// syntax error while parsing <context> - <what was found>; expected <token>". Say the same in
// the project's words: what was expected, what was found (the position is given by the caller).
std::string token_words(std::string t, bool as_key) {
  if (t == "string literal") return as_key ? "a key in double quotes" : "a string in double quotes";
  if (t == "'[', '{', or a literal")
    return "a value (object, array, string, number, true, false or null)";
  if (t == "end of input") return "the end of input";
  if (t == "number literal") return "a number";
  if (t == "true literal" || t == "false literal" || t == "null literal")
    return t.substr(0, t.find(' '));
  if (t == "':'") return "':' after the key";
  if (t == "','") return "','";
  return t;
}

std::string parse_reason(const std::string& what) {
  std::string r = what;
  const size_t column = r.find("column ");
  if (column != std::string::npos && r.find(": ", column) != std::string::npos)
    r = r.substr(r.find(": ", column) + 2);
  else if (const size_t bracket = r.find("] "); bracket != std::string::npos)
    r = r.substr(bracket + 2);
  const std::string head = "syntax error while parsing ";
  if (r.rfind(head, 0) != 0) return r;  // not a syntax error (e.g. a bad UTF-8 byte): keep it
  const size_t dash = r.find(" - ", head.size());
  if (dash == std::string::npos) return r;
  const std::string context = r.substr(head.size(), dash - head.size());
  std::string detail = r.substr(dash + 3), expected;
  if (const size_t e = detail.rfind("; expected "); e != std::string::npos) {
    expected = detail.substr(e + 11);
    detail = detail.substr(0, e);
  }
  const bool key = context == "object key";
  std::string found;
  if (detail.rfind("unexpected ", 0) == 0) {
    found = token_words(detail.substr(11), false);
  } else {
    // A lexer error: "invalid literal; last read: '{b'" and the like.
    std::string last;
    if (const size_t l = detail.find("; last read: "); l != std::string::npos) {
      last = detail.substr(l + 13);
      detail = detail.substr(0, l);
    }
    found = last.empty() ? detail : last + " (" + detail + ")";
  }
  const std::string in = context == "value"              ? "a value"
                         : key                           ? "an object key"
                         : context == "object separator" ? "an object"
                                                         : context;
  std::string out = "syntax error in " + in + ": ";
  if (!expected.empty()) out += "expected " + token_words(expected, key) + ", ";
  return out + "found " + found;
}

// One open object or array while parsing, for duplicate-key detection and its message.
struct Frame {
  bool is_object = false;
  std::string name;  // where this container sits, e.g. "design" or "factors[]"
  std::set<std::string> keys;
  std::string last_key;
  std::string indexed;  // the same with element indices, e.g. "factors[2]"
  size_t count = 0;     // elements of an array read so far
};

// Where the value being read sits, e.g. "operating_point.p_out_bar" or "dc_spans_deg[3]".
std::string current_key(const std::vector<Frame>& stack) {
  if (stack.empty()) return "";
  const Frame& f = stack.back();
  if (!f.is_object) return f.indexed + "[" + std::to_string(f.count) + "]";
  return f.indexed.empty() ? f.last_key : f.indexed + "." + f.last_key;
}

// nlohmann refuses a number beyond the double range as "number overflow parsing '1e400'" without a
// position; the token is found in the text (its first occurrence as a number is the one that
// failed, as an earlier one would have failed first).
std::string overflow_position(const std::string& text, const std::string& what) {
  const size_t q0 = what.find('\'');
  const size_t q1 = q0 == std::string::npos ? q0 : what.find('\'', q0 + 1);
  if (q1 == std::string::npos) return "";
  const std::string token = what.substr(q0 + 1, q1 - q0 - 1);
  auto number_char = [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == 'e' || c == 'E' ||
           c == '+' || c == '-';
  };
  for (size_t at = text.find(token); at != std::string::npos; at = text.find(token, at + 1)) {
    const size_t end = at + token.size();
    if ((at > 0 && number_char(text[at - 1])) || (end < text.size() && number_char(text[end])))
      continue;
    const auto [line, col] = line_col(text, at + 1);
    return ":" + std::to_string(line) + ":" + std::to_string(col);
  }
  return "";
}

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& where) {
  using nlohmann::json;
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
        stack.push_back({true, child_name(), {}, {}, current_key(stack), 0});
        break;
      case json::parse_event_t::array_start:
        stack.push_back({false, child_name(), {}, {}, current_key(stack), 0});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        stack.pop_back();
        if (!stack.empty() && !stack.back().is_object) ++stack.back().count;
        break;
      case json::parse_event_t::key: {
        Frame& f = stack.back();
        const auto key = parsed.get<std::string>();
        if (!f.keys.insert(key).second)
          throw InputError(where, "duplicate key \"" + key + "\"" +
                                      (f.name.empty() ? " at top level" : " in " + f.name));
        f.last_key = key;
        break;
      }
      case json::parse_event_t::value:
        if (!stack.empty() && !stack.back().is_object) ++stack.back().count;
        break;
    }
    return true;
  };
  try {
    return json::parse(text, check);
  } catch (const json::parse_error& e) {
    const auto [line, col] = line_col(text, e.byte);
    const std::string l = std::to_string(line), c = std::to_string(col);
    throw InputError(where + ":" + l + ":" + c, "malformed JSON at line " + l + ", column " + c +
                                                    ": " + parse_reason(e.what()));
  } catch (const json::out_of_range& e) {
    // Number overflow (406): a value such as 1e400 that no double holds.
    const std::string key = current_key(stack);
    throw InputError(where + overflow_position(text, e.what()) + (key.empty() ? "" : ": " + key),
                     parse_reason(e.what()) +
                         ": the number is beyond the range of a double (magnitude up to "
                         "1.8e308)");
  }
}

nlohmann::json read_json_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open " + what + " (" + std::strerror(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path, "cannot read " + what);
  return parse_json_text(buffer.str(), path);
}

JsonReader::JsonReader(const nlohmann::json& j, std::string where)
    : j_(j), where_(std::move(where)) {
  if (!j_.is_object()) throw InputError(where_, "expected an object, got " + type_name(j_));
}

std::string JsonReader::path(const char* key) const {
  // "file: key.path": the first level after a file name is separated by ": ".
  if (where_.empty()) return key;
  return where_ + (where_.find(": ") == std::string::npos ? ": " : ".") + key;
}

bool JsonReader::has(const char* key) const { return j_.contains(key); }

void JsonReader::only(std::initializer_list<const char*> allowed) const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    const std::string& k = it.key();
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (ok) continue;
    std::string best;
    size_t best_d = 1000;
    for (const char* a : allowed) {
      const size_t d = edit_distance(k, a);
      if (d < best_d) best_d = d, best = a;
    }
    std::ostringstream m;
    m << "unknown key '" << k << "'";
    if (best_d <= 3) m << " (did you mean '" << best << "'?)";
    m << "; allowed keys:";
    for (const char* a : allowed) m << " " << a;
    throw InputError(path(k.c_str()), m.str());
  }
}

const nlohmann::json& JsonReader::at(const char* key) const {
  auto it = j_.find(key);
  if (it == j_.end()) throw InputError(path(key), "missing required key");
  return *it;
}

double JsonReader::number(const char* key) const {
  const auto& v = at(key);
  if (!v.is_number()) throw InputError(path(key), "expected a number, got " + type_name(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(path(key), "expected a finite number");
  return x;
}

double JsonReader::number(const char* key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double JsonReader::number_in(const char* key, double lo, double hi) const {
  const double x = number(key);
  if (x < lo || x > hi) {
    std::ostringstream m;
    m << "value " << x << " is out of range: expected " << lo << " <= value <= " << hi;
    throw InputError(path(key), m.str());
  }
  return x;
}

double JsonReader::number_in(const char* key, double lo, double hi, double fallback) const {
  return has(key) ? number_in(key, lo, hi) : fallback;
}

int JsonReader::integer(const char* key, int lo, int hi, int fallback) const {
  if (!has(key)) return fallback;
  const auto& v = at(key);
  if (!v.is_number_integer())
    throw InputError(path(key), "expected an integer, got " + type_name(v));
  const long long x = v.get<long long>();
  if (x < lo || x > hi) {
    std::ostringstream m;
    m << "value " << x << " is out of range: expected " << lo << " <= value <= " << hi;
    throw InputError(path(key), m.str());
  }
  return static_cast<int>(x);
}

bool JsonReader::boolean(const char* key, bool fallback) const {
  if (!has(key)) return fallback;
  const auto& v = at(key);
  if (!v.is_boolean()) throw InputError(path(key), "expected true or false, got " + type_name(v));
  return v.get<bool>();
}

std::string JsonReader::string(const char* key) const {
  const auto& v = at(key);
  if (!v.is_string()) throw InputError(path(key), "expected a string, got " + type_name(v));
  return v.get<std::string>();
}

std::string JsonReader::string(const char* key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

std::vector<double> JsonReader::numbers(const char* key) const {
  const auto& v = at(key);
  if (!v.is_array())
    throw InputError(path(key), "expected an array of numbers, got " + type_name(v));
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number())
      throw InputError(path(key) + "[" + std::to_string(i) + "]",
                       "expected a number, got " + type_name(v[i]));
    out.push_back(v[i].get<double>());
  }
  return out;
}

JsonReader JsonReader::object(const char* key) const { return JsonReader(at(key), path(key)); }

std::vector<JsonReader> JsonReader::objects(const char* key) const {
  const auto& v = at(key);
  if (!v.is_array())
    throw InputError(path(key), "expected an array of objects, got " + type_name(v));
  std::vector<JsonReader> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], path(key) + "[" + std::to_string(i) + "]");
  return out;
}

}  // namespace vdvp
