#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/error.hpp"
#include "studies/canonical.hpp"

namespace vdvp::studies {
namespace {

using nlohmann::json;

// FIPS 180-2 Appendix B / NIST CSRC example values.
TEST(Sha256, FipsVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PaddingBoundaries) {
  // 55 bytes fit one padded block, 56 need two; 64 is a full block plus a padding block.
  // Values from an independent implementation (Python hashlib).
  EXPECT_EQ(sha256_hex(std::string(55, 'a')),
            "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  EXPECT_EQ(sha256_hex(std::string(56, 'a')),
            "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
  EXPECT_EQ(sha256_hex(std::string(64, 'a')),
            "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
}

TEST(CanonicalJson, SortedCompactAndNumberNormalised) {
  json a = json::parse(R"({"b": 1, "a": {"y": [1, 2.5, "x"], "x": null}, "c": true})");
  EXPECT_EQ(canonical_json(a), R"({"a":{"x":null,"y":[1,2.5,"x"]},"b":1,"c":true})");
}

TEST(CanonicalJson, KeyOrderDoesNotMatter) {
  json a = json::parse(R"({"speed_rpm": 1500, "p_out_bar": 5.2, "air_fraction": 0.005})");
  json b = json::parse(R"({"air_fraction": 0.005, "p_out_bar": 5.2, "speed_rpm": 1500})");
  EXPECT_EQ(canonical_json(a), canonical_json(b));
}

TEST(CanonicalJson, WholeDoublesEqualIntegers) {
  EXPECT_EQ(canonical_json(json::parse("1500")), "1500");
  EXPECT_EQ(canonical_json(json::parse("1500.0")), "1500");
  EXPECT_EQ(canonical_json(json::parse("1.5e3")), "1500");
  EXPECT_EQ(canonical_json(json(-0.0)), "0");
  EXPECT_EQ(canonical_json(json(-3.0)), "-3");
  EXPECT_EQ(canonical_json(json(uint64_t{18446744073709551615u})), "18446744073709551615");
  EXPECT_EQ(canonical_json(json(9223372036854775808.0)), "9223372036854775808");
  json a = {{"op", {{"speed_rpm", 1500}}}};
  json b = {{"op", {{"speed_rpm", 1500.0}}}};
  EXPECT_EQ(case_key(a, "v1"), case_key(b, "v1"));
}

TEST(CanonicalJson, ShortestRoundTripDoubles) {
  EXPECT_EQ(canonical_json(json(0.1)), "0.1");
  EXPECT_EQ(canonical_json(json(5.2)), "5.2");
  EXPECT_EQ(canonical_json(json(1.0 / 3.0)), "0.3333333333333333");
  EXPECT_EQ(canonical_json(json(1e-7)), "1e-07");
  EXPECT_EQ(canonical_json(json(1e300)), "1e+300");
  // Round trip: the text parses back to the same double.
  for (double x : {0.1, 2233.3333333333335, 1e-300, 6.02214076e23, -4.9e-324}) {
    EXPECT_EQ(json::parse(canonical_json(json(x))).get<double>(), x);
  }
}

TEST(CanonicalJson, StringsEscaped) {
  EXPECT_EQ(canonical_json(json("a\"b\\c\n")), R"("a\"b\\c\n")");
  EXPECT_EQ(canonical_json(json::object({{"k\"", 1}})), R"({"k\"":1})");
}

TEST(CanonicalJson, NonFiniteRejected) {
  EXPECT_THROW(canonical_json(json(std::nan(""))), InputError);
  EXPECT_THROW(canonical_json(json::array({1.0 / 0.0})), InputError);
}

TEST(CaseKey, AnyChangeChangesTheKey) {
  json base = json::parse(R"({"pump": {"vanes": 7, "R_mm": 29.0},
      "operating_point": {"speed_rpm": 1500, "p_out_bar": 5.2, "displacement_fraction": 1.0,
                          "temperature_C": 50, "air_fraction": 0.005}})");
  const std::string k0 = case_key(base, "v1");
  EXPECT_EQ(k0.size(), 64u);
  EXPECT_EQ(k0, case_key(base, "v1"));
  EXPECT_NE(k0, case_key(base, "v2"));

  json c = base;
  c["operating_point"]["p_out_bar"] = 5.2000000000000002;  // same double as 5.2
  EXPECT_EQ(k0, case_key(c, "v1"));
  c["operating_point"]["p_out_bar"] = 5.200000000000001;  // next representable double
  EXPECT_NE(k0, case_key(c, "v1"));
  c = base;
  c["pump"]["R_mm"] = 29.01;
  EXPECT_NE(k0, case_key(c, "v1"));
  c = base;
  c["model"] = json::object();
  EXPECT_NE(k0, case_key(c, "v1"));
  c = base;
  c["operating_point"]["speed_rpm"] = "1500";  // a string is not a number
  EXPECT_NE(k0, case_key(c, "v1"));
}

// Free text does not decide a result: editing a pump's notes or name keeps every key (and so
// resume); a named file counts by its content hash, not its path.
TEST(CaseKey, FreeTextIsNotPartOfTheKey) {
  const json base = json::parse(R"({"pump": {"name": "ref", "note": "n", "notes": {"g": "why"},
      "geometry": {"R_mm": 29.0, "note": "inner"}},
      "operating_point": {"speed_rpm": 1500, "note": "op"}, "model": {"run": {"note": "r"}}})");
  const std::string k0 = case_key(base, "v1");
  json c = base;
  c["pump"]["name"] = "renamed";
  c["pump"]["notes"] = "rewritten";
  c["pump"]["geometry"]["note"] = "other";
  c["operating_point"]["note"] = "other";
  c["model"]["run"].erase("note");
  c["name"] = "case name";
  c["note"] = "case note";
  EXPECT_EQ(case_key(c, "v1"), k0);
  c["pump"]["geometry"]["R_mm"] = 29.5;  // a number still counts
  EXPECT_NE(case_key(c, "v1"), k0);
  c = base;
  c["label"] = "Baseline";  // a design label is part of the point
  EXPECT_NE(case_key(c, "v1"), k0);
}

TEST(CaseKey, NamedFilesCountByContentNotPath) {
  const json base = json::parse(R"({"pump": {"area_file": "/a/areas.csv"},
      "operating_point": {"speed_rpm": 1500},
      "files_sha256": {"/pump/area_file": "1111111111111111111111111111111111111111111111111111111111111111"}})");
  const std::string k0 = case_key(base, "v1");
  json moved = base;
  moved["pump"]["area_file"] = "/elsewhere/renamed.csv";  // same bytes, other place
  EXPECT_EQ(case_key(moved, "v1"), k0);
  json edited = base;
  edited["files_sha256"]["/pump/area_file"] =
      "2222222222222222222222222222222222222222222222222222222222222222";
  EXPECT_NE(case_key(edited, "v1"), k0);
  // Without a hash the name itself is what there is to key on.
  json plain = base;
  plain.erase("files_sha256");
  EXPECT_NE(case_key(plain, "v1"), k0);
  moved.erase("files_sha256");
  EXPECT_NE(case_key(moved, "v1"), case_key(plain, "v1"));
  // Not an engine case (no operating_point): keyed as given, "name" included.
  EXPECT_NE(case_key(json{{"name", "a"}}, "v1"), case_key(json{{"name", "b"}}, "v1"));
}

TEST(CaseKey, PinnedValue) {
  // Pins the wrapping {"case":...,"model_version":...} so a silent format change is caught.
  json c = {{"operating_point", {{"speed_rpm", 1500}}}};
  EXPECT_EQ(canonical_json({{"case", c}, {"model_version", "v1"}}),
            R"({"case":{"operating_point":{"speed_rpm":1500}},"model_version":"v1"})");
  // Python: hashlib.sha256(<the string above>).hexdigest()
  EXPECT_EQ(case_key(c, "v1"), "89aef05e12283e6ca9d20336bd0706bde29ca1b83ff04938da652fe750b72e8b");
}

}  // namespace
}  // namespace vdvp::studies
