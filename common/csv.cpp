#include "common/csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/error.hpp"

namespace vdvp {
namespace {

bool blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// One pass over the text; `line` counts the line ends consumed so far (1-based).
class Splitter {
 public:
  Splitter(const std::string& text, const std::string& where) : t_(text), where_(where) {
    if (t_.compare(0, 3, "\xEF\xBB\xBF") == 0) i_ = 3;  // UTF-8 byte order mark
  }

  // The next row that is neither blank nor a comment; false at the end of the text.
  bool next(CsvRow& row) {
    while (i_ < t_.size()) {
      size_t k = i_;
      while (k < t_.size() && blank(t_[k])) ++k;
      if (at_eol(k)) {
        i_ = k;
        skip_eol();
        continue;
      }
      if (t_[k] == '#') {
        while (!at_eol(i_)) ++i_;
        skip_eol();
        continue;
      }
      row.line = line_;
      row.fields.clear();
      while (true) {
        row.fields.push_back(field(row));
        if (i_ < t_.size() && t_[i_] == ',') {
          ++i_;
          continue;
        }
        skip_eol();
        // A row of empty fields only (",,,"): spreadsheets write these for blank rows of a
        // range. Blank, like an empty line.
        bool empty = true;
        for (const auto& f : row.fields) empty = empty && f.empty();
        if (empty) break;
        return true;
      }
    }
    return false;
  }

 private:
  // '\n', "\r\n", a '\r' as the last byte, or the end of the text.
  bool at_eol(size_t k) const {
    if (k >= t_.size() || t_[k] == '\n') return true;
    return t_[k] == '\r' && (k + 1 >= t_.size() || t_[k + 1] == '\n');
  }
  void skip_eol() {
    if (i_ < t_.size() && t_[i_] == '\r') ++i_;
    if (i_ < t_.size() && t_[i_] == '\n') ++i_;
    ++line_;
  }
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(where_ + ":" + std::to_string(line), what);
  }

  std::string field(const CsvRow& row) {
    const std::string which = "field " + std::to_string(row.fields.size() + 1);
    while (i_ < t_.size() && blank(t_[i_])) ++i_;
    if (i_ < t_.size() && t_[i_] == '"') {
      const int opened = line_;
      std::string f;
      ++i_;
      while (true) {
        if (i_ >= t_.size()) fail(opened, "the quote opening " + which + " is never closed");
        const char c = t_[i_];
        if (c == '"') {
          if (i_ + 1 < t_.size() && t_[i_ + 1] == '"') {  // "" is one quote
            f += '"';
            i_ += 2;
            continue;
          }
          ++i_;
          break;
        }
        if (c == '\r' && i_ + 1 < t_.size() && t_[i_ + 1] == '\n') ++i_;  // CRLF kept as LF
        if (t_[i_] == '\n') ++line_;
        f += t_[i_++];
      }
      while (i_ < t_.size() && blank(t_[i_])) ++i_;
      if (!at_eol(i_) && t_[i_] != ',') fail(line_, "text after the closing quote of " + which);
      return f;
    }
    const size_t b = i_;
    while (!at_eol(i_) && t_[i_] != ',') {
      if (t_[i_] == '"')
        fail(line_,
             "quote inside unquoted " + which + " (quote the whole field, doubling the quote)");
      ++i_;
    }
    return std::string(trim(std::string_view(t_).substr(b, i_ - b)));
  }

  const std::string& t_;
  const std::string& where_;
  size_t i_ = 0;
  int line_ = 1;
};

}  // namespace

int CsvTable::find(const std::string& name) const {
  for (size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return static_cast<int>(c);
  return -1;
}

std::string CsvTable::where(const CsvRow& row) const {
  return path + ":" + std::to_string(row.line);
}

std::string CsvTable::column_label(size_t col) const {
  return "column " + std::to_string(col + 1) + " \"" + (col < header.size() ? header[col] : "") +
         "\"";
}

CsvTable parse_csv_text(const std::string& text, const std::string& where,
                        const CsvOptions& options) {
  CsvTable t;
  t.path = where;
  Splitter split(text, where);
  CsvRow row;
  if (!split.next(row))
    throw InputError(where, "no header line (the file is empty or holds only comments)");
  // Excel's separator hint "sep=," as the first line: skip it; any other separator is refused.
  if (row.fields.size() == 2 && row.fields[0] == "sep=" && row.fields[1].empty()) {
    if (!split.next(row)) throw InputError(where, "no header line after \"sep=,\"");
  } else if (row.fields.size() == 1 && row.fields[0].rfind("sep=", 0) == 0) {
    throw InputError(where + ":" + std::to_string(row.line),
                     "the file declares the separator \"" + row.fields[0].substr(4) +
                         "\"; vdvp reads comma-separated CSV (save it as CSV with commas)");
  }
  t.header_line = row.line;
  t.header = std::move(row.fields);
  const std::string header_where = where + ":" + std::to_string(t.header_line);
  for (size_t c = 0; c < t.header.size(); ++c) {
    if (t.header[c].empty())
      throw InputError(header_where, "empty name for column " + std::to_string(c + 1));
    for (size_t e = 0; e < c; ++e)
      if (t.header[e] == t.header[c])
        throw InputError(header_where, "duplicate column name \"" + t.header[c] + "\" (columns " +
                                           std::to_string(e + 1) + " and " + std::to_string(c + 1) +
                                           ")");
  }
  while (split.next(row)) {
    if (options.refuse_ragged && row.fields.size() != t.header.size())
      throw InputError(t.where(row), "expected " + std::to_string(t.header.size()) + " fields (" +
                                         join(t.header) + "), found " +
                                         std::to_string(row.fields.size()));
    t.rows.push_back(std::move(row));
    row = CsvRow{};
  }
  return t;
}

CsvTable read_csv_file(const std::string& path, const std::string& what,
                       const CsvOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open " + what + " (" + std::strerror(errno) + ")");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path, "cannot read " + what);
  return parse_csv_text(buffer.str(), path, options);
}

std::optional<double> parse_number(std::string_view field) {
  double v = 0.0;
  const char* end = field.data() + field.size();
  const auto [p, ec] = std::from_chars(field.data(), end, v);
  if (field.empty() || ec != std::errc() || p != end) return std::nullopt;
  return v;
}

double csv_number(const CsvTable& table, const CsvRow& row, size_t col) {
  const std::string& f = row.fields.at(col);
  const auto v = parse_number(f);
  if (!v || !std::isfinite(*v))
    throw InputError(table.where(row),
                     table.column_label(col) + ": \"" + f + "\" is not a finite number");
  return *v;
}

std::string format_factor(double x) {
  if (!std::isfinite(x)) return "";
  char buf[64];
  double shown = x;
  for (int digits = 1; digits <= 12; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    const double back = std::strtod(buf, nullptr);
    if (std::abs(back - x) <= 1e-12 * std::abs(x)) {
      shown = back;  // printed below in its shortest form: 1500, not 1.5e+03
      break;
    }
  }
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, shown);
  (void)ec;
  return std::string(buf, end);
}

}  // namespace vdvp
