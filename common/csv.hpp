#pragma once
// The one CSV reader beneath every table the project reads (fit data, DOE point files, area
// files): RFC 4180 fields, our own line numbers, and errors that read "<file>:<line>: <what>".
// What a column means is left to the caller; this only splits text into named fields.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vdvp {

struct CsvRow {
  int line = 0;  // 1-based line of the file on which the row starts
  std::vector<std::string> fields;
};

struct CsvTable {
  std::string path;  // as given, for messages
  int header_line = 0;
  std::vector<std::string> header;
  std::vector<CsvRow> rows;

  int find(const std::string& name) const;     // header index, -1 when absent
  std::string where(const CsvRow& row) const;  // "<file>:<line>"
  // "column <n> \"<name>\"" (1-based), for messages about one field.
  std::string column_label(size_t col) const;
};

struct CsvOptions {
  // When false, rows may have a field count other than the header's; the caller words its own
  // message (a format with a fixed column list, say).
  bool refuse_ragged = true;
};

// Splits CSV text. The first line that is neither blank nor a comment ('#' as its first
// non-blank character) is the header; every later such line starts one row. Handles a UTF-8 BOM,
// CRLF or LF line ends, quoted fields ("a,b", doubled quotes "" for one quote, line ends inside
// quotes) and trims blanks around fields (not inside quotes), as spreadsheets write them: a row
// of empty fields only (",,,") is blank, and Excel's "sep=," first line is skipped (another
// declared separator is refused). Throws InputError, where =
// "<where>:<line>", for an unclosed quote, text after a closing quote, a quote inside an unquoted
// field, an empty or duplicate header name, or (see CsvOptions) a ragged row; and InputError
// naming `where` when there is no header. A header without rows is returned as such.
CsvTable parse_csv_text(const std::string& text, const std::string& where,
                        const CsvOptions& options = {});
// Reads and splits a file; "cannot open <what> (<reason>)" when it cannot be read.
CsvTable read_csv_file(const std::string& path, const std::string& what,
                       const CsvOptions& options = {});

// The whole field as a number (std::from_chars: no locale, no leading '+', no trailing text);
// nullopt otherwise. "nan" and "inf" parse (as non-finite values).
std::optional<double> parse_number(std::string_view field);
// Field `col` of `row` as a finite number; else InputError
// "<file>:<line>: column <n> \"<name>\": \"<text>\" is not a finite number".
double csv_number(const CsvTable& table, const CsvRow& row, size_t col);

// A factor or operating-point value as the user wrote it: the shortest text at up to 12
// significant digits when that is within 1e-12 (relative) of x, so the rounding of computed
// levels and echoes does not show (0.6000000000000205 -> "0.6"); otherwise the shortest text
// that round-trips. "" for a non-finite x.
std::string format_factor(double x);

}  // namespace vdvp
