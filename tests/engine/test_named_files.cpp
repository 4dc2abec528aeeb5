// The files a pump names (engine/io/named_files.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/io/named_files.hpp"

namespace vdvp::engine {
namespace {

nlohmann::json reference() {
  std::ifstream in(std::string(VDVP_SOURCE_DIR) + "/studies/pumps/reference.json");
  return nlohmann::json::parse(in);
}

TEST(NamedFiles, NamedFilesBecomeAbsoluteAgainstTheNamingFile) {
  nlohmann::json j = reference();
  j["area_file"] = "../tables/areas.csv";
  j["adjustment"]["spring"] = "/abs/spring.json";
  j["adjustment"]["leakage"] = "leak.json";
  const auto files = pump_named_files(j);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].pointer, "/area_file");
  EXPECT_EQ(files[1].key, "adjustment.spring");
  EXPECT_EQ(files[2].path, "leak.json");
  const nlohmann::json a = pump_with_absolute_files(j, "/data/pumps");
  EXPECT_EQ(a["area_file"], "/data/tables/areas.csv");
  EXPECT_EQ(a["adjustment"]["spring"], "/abs/spring.json");
  EXPECT_EQ(a["adjustment"]["leakage"], "/data/pumps/leak.json");
  EXPECT_EQ(a["geometry"], j["geometry"]);
  // A relative base directory is taken from the working directory.
  const nlohmann::json r = pump_with_absolute_files(j, "pumps");
  EXPECT_EQ(r["adjustment"]["leakage"],
            (std::filesystem::current_path() / "pumps" / "leak.json").string());
  // Inline sub-models name no file.
  EXPECT_TRUE(pump_named_files(reference()).empty());
}

}  // namespace
}  // namespace vdvp::engine
