#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/csv.hpp"
#include "common/error.hpp"
#include "tests/support.hpp"

namespace vdvp {
namespace {

using test_support::error_of;
using test_support::TempDir;
using Fields = std::vector<std::string>;

CsvTable parse(const std::string& text) { return parse_csv_text(text, "t.csv"); }

TEST(Csv, HeaderRowsAndLineNumbers) {
  const CsvTable t = parse("a,b\n1,2\n3,4\n");
  EXPECT_EQ(t.path, "t.csv");
  EXPECT_EQ(t.header_line, 1);
  EXPECT_EQ(t.header, (Fields{"a", "b"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1].line, 3);
  EXPECT_EQ(t.rows[1].fields, (Fields{"3", "4"}));
  EXPECT_EQ(t.where(t.rows[1]), "t.csv:3");
  EXPECT_EQ(t.find("b"), 1);
  EXPECT_EQ(t.find("c"), -1);
  EXPECT_EQ(t.column_label(1), "column 2 \"b\"");
  // No final line end, and an empty last field.
  const CsvTable u = parse("a,b\n1,");
  EXPECT_EQ(u.rows.at(0).fields, (Fields{"1", ""}));
}

TEST(Csv, ByteOrderMarkAndCrlf) {
  const CsvTable t = parse(
      "\xEF\xBB\xBF"
      "a,b\r\n1,2\r\n\r\n3,4\r\n");
  EXPECT_EQ(t.header, (Fields{"a", "b"}));  // the BOM is not part of the first name
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].fields, (Fields{"1", "2"}));  // no '\r' left on the last field
  EXPECT_EQ(t.rows[1].line, 4);
  EXPECT_EQ(t.rows[1].fields, (Fields{"3", "4"}));
}

TEST(Csv, QuotedFieldsWithCommasDoubledQuotesAndLineEnds) {
  const CsvTable t = parse(
      "name,note\n"
      "\"a, b\",\"say \"\"hi\"\"\"\n"
      "  \"  padded  \"  ,\"two\r\nlines\"\n"
      "\"\",x\n"
      "last,1\n");
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0].fields, (Fields{"a, b", "say \"hi\""}));
  // Blanks outside the quotes go, blanks inside stay; CRLF inside quotes is one '\n'.
  EXPECT_EQ(t.rows[1].fields, (Fields{"  padded  ", "two\nlines"}));
  EXPECT_EQ(t.rows[1].line, 3);
  EXPECT_EQ(t.rows[2].fields, (Fields{"", "x"}));
  EXPECT_EQ(t.rows[2].line, 5);  // the quoted line end counted
  EXPECT_EQ(t.rows[3].line, 6);
}

TEST(Csv, WhatSpreadsheetsWrite) {
  // Excel "CSV UTF-8": BOM, every text field quoted (the header too), CRLF, a field with a comma
  // and doubled quotes, and rows of empty fields for the blank rows of the range.
  const CsvTable t = parse(
      "\xEF\xBB\xBF\"speed_rpm\",\"p_out_bar\",\"note\"\r\n"
      "600,5,\"low, \"\"idle\"\"\"\r\n"
      ",,\r\n"
      "\"5500\",18,\r\n"
      ",,\r\n");
  EXPECT_EQ(t.header, (Fields{"speed_rpm", "p_out_bar", "note"}));
  EXPECT_EQ(t.find("speed_rpm"), 0);  // no invisible BOM in the first name
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].fields, (Fields{"600", "5", "low, \"idle\""}));
  EXPECT_EQ(t.rows[1].line, 4);
  EXPECT_EQ(csv_number(t, t.rows[1], 0), 5500.0);  // a quoted number is a number
  // Excel's separator hint line is skipped; another separator is refused, naming it.
  const CsvTable h = parse("sep=,\r\na,b\r\n1,2\r\n");
  EXPECT_EQ(h.header, (Fields{"a", "b"}));
  EXPECT_EQ(h.header_line, 2);
  const std::string semi = error_of([] { parse("sep=;\na;b\n1;2\n"); });
  EXPECT_NE(semi.find("t.csv:1: "), std::string::npos) << semi;
  EXPECT_NE(semi.find("\";\""), std::string::npos) << semi;
}

TEST(Csv, FactorsPrintedAtTheirGivenPrecision) {
  EXPECT_EQ(format_factor(0.6000000000000205), "0.6");
  EXPECT_EQ(format_factor(0.6000000000000001), "0.6");
  EXPECT_EQ(format_factor(5.600000000000105), "5.6");
  EXPECT_EQ(format_factor(1500), "1500");
  EXPECT_EQ(format_factor(1.5e-7), "1.5e-07");
  EXPECT_EQ(format_factor(-0.25), "-0.25");
  EXPECT_EQ(format_factor(0), "0");
  EXPECT_EQ(format_factor(2.0 / 3.0), "0.666666666667");  // a value with more digits: 12 of them
  EXPECT_EQ(format_factor(1234.5678901234), "1234.5678901234");
  EXPECT_EQ(format_factor(std::nan("")), "");
}

TEST(Csv, CommentsBlankLinesAndWhitespace) {
  const CsvTable t = parse("# about\n\n   \n  # indented comment\n a , b\t\n# mid\n 1 ,\t2 \n\n");
  EXPECT_EQ(t.header_line, 5);
  EXPECT_EQ(t.header, (Fields{"a", "b"}));
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0].line, 7);
  EXPECT_EQ(t.rows[0].fields, (Fields{"1", "2"}));
  // A '#' inside a row is data, not a comment.
  EXPECT_EQ(parse("a,b\n1,#2\n").rows.at(0).fields, (Fields{"1", "#2"}));
}

TEST(Csv, RaggedRowRefusedWithFileAndLine) {
  EXPECT_EQ(error_of([] { parse("a,b\n1,2\n\n1,2,3\n"); }),
            "t.csv:4: expected 2 fields (a, b), found 3");
  EXPECT_EQ(error_of([] { parse("a,b\n1\n"); }), "t.csv:2: expected 2 fields (a, b), found 1");
  // Unless the caller checks the count itself.
  const CsvTable t = parse_csv_text("a,b\n1\n", "t.csv", {.refuse_ragged = false});
  EXPECT_EQ(t.rows.at(0).fields, (Fields{"1"}));
}

TEST(Csv, BadHeaderNamesRefused) {
  EXPECT_EQ(error_of([] { parse("# c\na,b,a\n1,2,3\n"); }),
            "t.csv:2: duplicate column name \"a\" (columns 1 and 3)");
  EXPECT_EQ(error_of([] { parse("a,,b\n"); }), "t.csv:1: empty name for column 2");
  EXPECT_EQ(error_of([] { parse("a, \"\" \n"); }), "t.csv:1: empty name for column 2");
  EXPECT_NE(error_of([] { parse("# only\n\n"); }).find("t.csv: no header line"), std::string::npos);
  EXPECT_NE(error_of([] { parse(""); }).find("empty"), std::string::npos);
  // A header alone is a table without rows; the reader's caller says whether that is wrong.
  EXPECT_TRUE(parse("a,b\n").rows.empty());
}

TEST(Csv, QuoteErrorsNameTheLine) {
  EXPECT_EQ(error_of([] { parse("a,b\n1,\"open\n2,3\n"); }),
            "t.csv:2: the quote opening field 2 is never closed");
  EXPECT_EQ(error_of([] { parse("a,b\n1,\"x\"y\n"); }),
            "t.csv:2: text after the closing quote of field 2");
  EXPECT_NE(error_of([] { parse("a,b\n1,x\"y\n"); }).find("t.csv:2: quote inside unquoted field 2"),
            std::string::npos);
}

TEST(Csv, Numbers) {
  EXPECT_EQ(parse_number("1.5"), 1.5);
  EXPECT_EQ(parse_number("-2e-3"), -2e-3);
  EXPECT_TRUE(std::isnan(*parse_number("nan")));
  EXPECT_TRUE(std::isinf(*parse_number("-inf")));
  for (const char* bad : {"", "1.5x", "x", "1,5", " 1", "+1", "0x10"})
    EXPECT_FALSE(parse_number(bad).has_value()) << bad;

  const CsvTable t = parse("speed_rpm,p_out_bar\n1500,5\n\n1500,abc\n1500,inf\n");
  EXPECT_EQ(csv_number(t, t.rows[0], 1), 5.0);
  EXPECT_EQ(error_of([&] { csv_number(t, t.rows[1], 1); }),
            "t.csv:4: column 2 \"p_out_bar\": \"abc\" is not a finite number");
  EXPECT_EQ(error_of([&] { csv_number(t, t.rows[2], 1); }),
            "t.csv:5: column 2 \"p_out_bar\": \"inf\" is not a finite number");
}

TEST(CsvFile, ReadsAFileAndNamesItOnErrors) {
  TempDir dir;
  const std::string p = dir.file("x.csv");
  test_support::write_text(p, "\xEF\xBB\xBFx\r\n1\r\n2,3\r\n");
  EXPECT_EQ(error_of([&] { read_csv_file(p, "points file"); }),
            p + ":3: expected 1 fields (x), found 2");
  test_support::write_text(p, "x\r\n1\r\n");
  EXPECT_EQ(read_csv_file(p, "points file").rows.at(0).fields, (Fields{"1"}));
  const std::string none = dir.file("none.csv");
  EXPECT_EQ(error_of([&] { read_csv_file(none, "area file"); }),
            none + ": cannot open area file (No such file or directory)");
}

}  // namespace
}  // namespace vdvp
