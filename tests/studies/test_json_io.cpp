#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.hpp"
#include "studies/json_io.hpp"
#include "tests/support.hpp"

namespace vdvp::studies {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::error_of;

// A fresh directory per test, removed afterwards.
class JsonIo : public test_support::TempDirTest {};

TEST_F(JsonIo, ResolvePath) {
  EXPECT_EQ(resolve_path("../pumps/p.json", "/x/studies/cases/c.json"), "/x/studies/pumps/p.json");
  EXPECT_EQ(resolve_path("/abs/p.json", "/x/c.json"), "/abs/p.json");
  EXPECT_EQ(resolve_path("p.json", "c.json"), "p.json");
}

TEST_F(JsonIo, ResolveCaseInlinesPumpRelativeToCaseFile) {
  write("pumps/p.json", R"({"vanes": 7})");
  const auto c = write("cases/c.json", R"({"pump": "../pumps/p.json", "name": "c", "note": "doc",
      "operating_point": {"speed_rpm": 1500}, "model": {"revolutions": 3}})");
  // Referred to as a string from a study in another directory.
  const auto study = (dir_ / "doe" / "s.json").string();
  const json r = resolve_case("../cases/c.json", study);
  EXPECT_EQ(r, json::parse(R"({"pump": {"vanes": 7}, "operating_point": {"speed_rpm": 1500},
                                "model": {"revolutions": 3}})"));
  EXPECT_EQ(resolve_case(c, "/elsewhere/x.json"), r);  // absolute reference
}

TEST_F(JsonIo, ResolveInlineCaseRelativeToReferringFile) {
  write("pumps/p.json", R"({"vanes": 7})");
  const json inline_case = {{"pump", "pumps/p.json"}, {"operating_point", {{"speed_rpm", 600}}}};
  const json r = resolve_case(inline_case, (dir_ / "study.json").string());
  EXPECT_EQ(r["pump"], json({{"vanes", 7}}));
  EXPECT_FALSE(r.contains("model"));
  const json with_pump = {{"pump", {{"vanes", 9}}}, {"operating_point", json::object()}};
  EXPECT_EQ(resolve_case(with_pump, "x.json")["pump"]["vanes"], 9);
}

// Files a pump names resolve against the pump file (as `vdvp simulate` does), not against the
// working directory of the later run, and carry their content hash for the case key.
TEST_F(JsonIo, FilesNamedByThePumpBecomeAbsoluteWithTheirHash) {
  write("pumps/areas.csv", "abc");
  write("pumps/spring.json", R"({"model": "linear", "k_N_per_mm": 3})");
  write("pumps/p.json", R"({"area_file": "areas.csv",
      "adjustment": {"spring": "spring.json", "leakage": {"case_drain": {"c3": 1}}}})");
  write("cases/c.json", R"({"pump": "../pumps/p.json", "operating_point": {}})");
  const json r = resolve_case("cases/c.json", (dir_ / "s.json").string());
  const std::string pumps = fs::absolute(dir_ / "pumps").lexically_normal().string();
  EXPECT_EQ(r["pump"]["area_file"], pumps + "/areas.csv");
  EXPECT_EQ(r["pump"]["adjustment"]["spring"], pumps + "/spring.json");
  EXPECT_TRUE(r["pump"]["adjustment"]["leakage"].is_object());
  // sha256("abc"), FIPS 180-4 example.
  EXPECT_EQ(r["files_sha256"]["/pump/area_file"],
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(r["files_sha256"].size(), 2u);
  // An inline pump's files resolve against the file holding it; a missing one is named.
  const json inline_case = {{"pump", {{"area_file", "pumps/areas.csv"}}},
                            {"operating_point", json::object()}};
  const std::string study = (dir_ / "s.json").string();
  EXPECT_EQ(resolve_case(inline_case, study)["pump"]["area_file"], pumps + "/areas.csv");
  const json missing = {{"pump", {{"area_file", "nowhere.csv"}}},
                        {"operating_point", json::object()}};
  const std::string msg = error_of([&] { resolve_case(missing, study); });
  EXPECT_EQ(msg.rfind(study + ": pump.area_file: cannot open ", 0), 0u) << msg;
  EXPECT_NE(msg.find("nowhere.csv"), std::string::npos) << msg;
  // No named file, no hash map.
  EXPECT_FALSE(resolve_case(json::parse(R"({"pump": {}, "operating_point": {}})"), study)
                   .contains("files_sha256"));
}

TEST_F(JsonIo, BadCasesNamed) {
  const std::string s = (dir_ / "s.json").string();
  EXPECT_NE(error_of([&] {
              resolve_case(json::parse(R"({"operating_point": {}})"), s);
            }).find("no \"pump\""),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              resolve_case(json::parse(R"({"pump": {}})"), s);
            }).find("no \"operating_point\""),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              resolve_case(json::parse(R"({"pump": 3, "operating_point": {}})"), s);
            }).find("\"pump\" must be"),
            std::string::npos);
  const std::string typo =
      error_of([&] { resolve_case(json::parse(R"({"pump": {}, "operating_piont": {}})"), s); });
  EXPECT_NE(typo.find("unknown key \"operating_piont\""), std::string::npos) << typo;
  EXPECT_NE(typo.find("operating_point"), std::string::npos) << typo;  // lists allowed keys
  const std::string missing = error_of(
      [&] { resolve_case(json::parse(R"({"pump": "nope.json", "operating_point": {}})"), s); });
  EXPECT_NE(missing.find((dir_ / "nope.json").string()), std::string::npos) << missing;
  EXPECT_NE(error_of([&] { resolve_case(json(3), s); }).find("must be a file name"),
            std::string::npos);
}

}  // namespace
}  // namespace vdvp::studies
