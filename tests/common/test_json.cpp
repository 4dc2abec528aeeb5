#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.hpp"
#include "common/json.hpp"
#include "tests/support.hpp"

namespace vdvp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::error_of;

// A fresh directory per test, removed afterwards.
class JsonFile : public test_support::TempDirTest {};

TEST_F(JsonFile, LoadsValidFile) {
  const auto p = write("a.json", R"({"x": [1, 2], "y": {"z": "w"}})");
  EXPECT_EQ(read_json_file(p, "file"), json::parse(R"({"x": [1, 2], "y": {"z": "w"}})"));
}

TEST_F(JsonFile, ParseErrorHasLineAndColumn) {
  // The missing comma is detected on the token "b" (line 3, columns 3-5); like nlohmann, the
  // position is that of the last character read, the token's closing quote.
  const auto p = write("bad.json", "{\n  \"a\": 1\n  \"b\": 2\n}\n");
  const std::string msg = error_of([&] { read_json_file(p, "file"); });
  EXPECT_EQ(msg.rfind(p + ":3:5: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("syntax error"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("json.exception"), std::string::npos) << msg;
}

TEST_F(JsonFile, ParseErrorOnFirstLineAndAtEnd) {
  const auto p1 = write("bad1.json", "{\"a\": tru}");
  EXPECT_EQ(error_of([&] { read_json_file(p1, "file"); }).rfind(p1 + ":1:", 0), 0u);
  const auto p2 = write("bad2.json", "{\"a\": [1, 2,\n");
  const std::string msg = error_of([&] { read_json_file(p2, "file"); });
  EXPECT_EQ(msg.rfind(p2 + ":2:", 0), 0u) << msg;
  EXPECT_NE(msg.find("end of input"), std::string::npos) << msg;
}

TEST_F(JsonFile, MissingFileNamed) {
  const std::string p = (dir_ / "nope.json").string();
  const std::string msg = error_of([&] { read_json_file(p, "file"); });
  EXPECT_NE(msg.find(p), std::string::npos);
  EXPECT_NE(msg.find("cannot open"), std::string::npos);
}

TEST_F(JsonFile, DuplicateKeyRefused) {
  const auto p = write("dup.json", R"({"design": {"seed": 1, "type": "random", "seed": 2}})");
  const std::string msg = error_of([&] { read_json_file(p, "file"); });
  EXPECT_NE(msg.find("duplicate key \"seed\" in design"), std::string::npos) << msg;
  // The same key in sibling objects is fine.
  const auto ok = write("ok.json", R"({"a": {"k": 1}, "b": [{"k": 1}, {"k": 2}], "k": 3})");
  EXPECT_NO_THROW(read_json_file(ok, "file"));
}

TEST_F(JsonFile, MessageIsOursAndStatesLineAndColumnInWords) {
  // The wording every command shows (vdvp simulate, geometry, sweep): "malformed JSON", the
  // position in words too (column 39: the "}" after the trailing comma), and never the
  // library's own prefix.
  const auto p = write("pump.json", "{\"name\": \"x\", \"geometry\": {\"l_mm\": 41,}}");
  const std::string msg = error_of([&] { read_json_file(p, "pump file"); });
  EXPECT_EQ(msg.rfind(p + ":1:39: malformed JSON at line 1, column 39: ", 0), 0u) << msg;
  EXPECT_EQ(msg.find("json.exception"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("parse error at"), std::string::npos) << msg;
}

TEST_F(JsonFile, ParseErrorSaysWhatWasExpectedInOurWords) {
  // The brief's example: an unquoted key. No library text ("while parsing", "last read",
  // "string literal"), but what was expected where.
  const auto p = write("key.json", "{b: 1}");
  const std::string msg = error_of([&] { read_json_file(p, "file"); });
  EXPECT_EQ(msg.rfind(p + ":1:2: malformed JSON at line 1, column 2: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("expected a key in double quotes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("found"), std::string::npos) << msg;
  for (const char* lib : {"while parsing", "last read", "string literal", "json.exception"})
    EXPECT_EQ(msg.find(lib), std::string::npos) << lib << " in: " << msg;
  // A missing value and a missing ':' say so.
  const std::string v = error_of([&] { read_json_file(write("v.json", "{\"a\": }"), "file"); });
  EXPECT_NE(v.find("expected a value"), std::string::npos) << v;
  const std::string c = error_of([&] { read_json_file(write("c.json", "{\"a\" 1}"), "file"); });
  EXPECT_NE(c.find("expected ':' after the key"), std::string::npos) << c;
  // Text after the document.
  const std::string e = error_of([&] { read_json_file(write("e.json", "{} x"), "file"); });
  EXPECT_NE(e.find("expected the end of input"), std::string::npos) << e;
}

TEST_F(JsonFile, CannotOpenNamesWhatAndWhy) {
  const std::string p = (dir_ / "nope.json").string();
  EXPECT_EQ(error_of([&] { read_json_file(p, "pump file"); }),
            p + ": cannot open pump file (No such file or directory)");
}

TEST_F(JsonFile, DuplicateKeyNamesItsObjectPath) {
  const auto p = write("d.json", R"({"a": {"b": [{"k": 1, "k": 2}]}})");
  EXPECT_EQ(error_of([&] { read_json_file(p, "file"); }), p + ": duplicate key \"k\" in a.b[]");
  const auto top = write("t.json", R"({"k": 1, "k": 2})");
  EXPECT_EQ(error_of([&] { read_json_file(top, "file"); }),
            top + ": duplicate key \"k\" at top level");
}

// A number no double holds was nlohmann's bare out_of_range.406 (exit 1, no file, no key).
TEST_F(JsonFile, NumberOverflowNamesFileKeyAndPosition) {
  const auto p =
      write("o.json", "{\"operating_point\": {\"speed_rpm\": 1500,\n  \"p_out_bar\": 1e400}}");
  std::string msg;
  try {
    read_json_file(p, "case file");
    ADD_FAILURE() << "1e400 accepted";
  } catch (const InputError& e) {
    msg = e.what();
  }
  EXPECT_EQ(msg.rfind(p + ":2:16: operating_point.p_out_bar: number overflow parsing '1e400'", 0),
            0u)
      << msg;
  EXPECT_NE(msg.find("range of a double"), std::string::npos) << msg;
  // In an array the element is counted, nested containers included.
  const auto a = write("a.json", R"({"g": {"spans": [1, [2, 3], {"x": 4}, -1e999]}})");
  EXPECT_NE(error_of([&] { read_json_file(a, "file"); }).find(a + ":1:39: g.spans[3]: "),
            std::string::npos)
      << error_of([&] { read_json_file(a, "file"); });
  // The duplicate-key message keeps its "[]" form.
  const auto d = write("d.json", R"({"a": [{"k": 1}, {"k": 1, "k": 2}]})");
  EXPECT_EQ(error_of([&] { read_json_file(d, "file"); }), d + ": duplicate key \"k\" in a[]");
}

TEST(JsonText, ParsesWithTheGivenName) {
  EXPECT_EQ(parse_json_text(" [1, {\"a\": null}] ", "mem"), json::parse(R"([1, {"a": null}])"));
  EXPECT_EQ(error_of([] { parse_json_text("{\n\n  1}", "mem"); }).rfind("mem:3:3: ", 0), 0u);
  // A UTF-8 byte order mark is skipped.
  EXPECT_EQ(parse_json_text("\xEF\xBB\xBF{\"a\": 1}", "mem"), json::parse(R"({"a": 1})"));
}

TEST(JsonReaderTest, UnknownKeySuggestsTheClosestAndNamesThePath) {
  const json j = json::parse(R"({"geometry": {"l_mn": 41}})");
  const JsonReader r(j, "pump.json");
  const std::string msg = error_of([&] { r.object("geometry").only({"l_mm", "r_mm"}); });
  EXPECT_EQ(msg,
            "pump.json: geometry.l_mn: unknown key 'l_mn' (did you mean 'l_mm'?); "
            "allowed keys: l_mm r_mm");
}

}  // namespace
}  // namespace vdvp
