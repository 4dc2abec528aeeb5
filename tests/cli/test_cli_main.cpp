// The conventions every vdvp command shares (cli/main.cpp), through the built binary: --version
// as text and JSON, errors as one JSON object on stderr with --json, the global -q/-v flags.
#include <gtest/gtest.h>

#include <regex>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const std::string kPump = source_path("studies/pumps/reference.json");

TEST(CliMain, VersionNamesVersionShaAndModel) {
  const RunResult r = run_vdvp({"--version"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(std::regex_search(r.out, std::regex("^vdvp [0-9]+\\.[0-9]+\\.[0-9]+\n"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\ngit ([0-9a-f]{40}|unknown)( \\(dirty\\))?\n")))
      << r.out;
  EXPECT_NE(r.out.find("\nmodel vdvp-full-3\n"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << describe(r);
}

TEST(CliMain, VersionAsJson) {
  const RunResult r = run_vdvp({"--version", "--json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(
      std::regex_match(j["version"].get<std::string>(), std::regex("[0-9]+\\.[0-9]+\\.[0-9]+")));
  EXPECT_TRUE(
      std::regex_match(j["git_sha"].get<std::string>(), std::regex("[0-9a-f]{40}|unknown")));
  EXPECT_TRUE(j["git_dirty"].is_boolean());
  EXPECT_EQ(j["model_version"], "vdvp-full-3");
  // The text form says the same.
  const RunResult t = run_vdvp({"--version"});
  EXPECT_NE(t.out.find("vdvp " + j["version"].get<std::string>() + "\n"), std::string::npos);
  EXPECT_NE(t.out.find("git " + j["git_sha"].get<std::string>()), std::string::npos);
}

TEST(CliMain, BadInputWithJsonIsOneJsonObjectOnStderr) {
  const TempDir dir;
  nlohmann::json pump = read_json(kPump);
  pump["geometry"]["R_mm"] = "large";
  write_json(dir.file("pump.json"), pump);
  const RunResult r = run_vdvp({"geometry", dir.file("pump.json"), "--json"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.err);  // throws unless exactly one value
  ASSERT_TRUE(j.contains("error")) << r.err;
  const nlohmann::json& e = j["error"];
  EXPECT_EQ(e["exit_code"], 2);
  EXPECT_EQ(e["kind"], "bad_input");
  EXPECT_NE(e["where"].get<std::string>().find(dir.file("pump.json")), std::string::npos) << r.err;
  EXPECT_NE((e["where"].get<std::string>() + e["message"].get<std::string>()).find("R_mm"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(e["message"].get<std::string>().empty());
}

TEST(CliMain, BadInputWithoutJsonIsOnePlainLine) {
  const TempDir dir;
  const RunResult r = run_vdvp({"geometry", dir.file("nope.json")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_EQ(r.err.rfind("vdvp: error: ", 0), 0u) << describe(r);
  EXPECT_NE(r.err.find(dir.file("nope.json")), std::string::npos) << describe(r);
  EXPECT_EQ(r.err.find('{'), std::string::npos) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
}

TEST(CliMain, ParseErrorWithJsonIsJsonToo) {
  const RunResult r = run_vdvp({"geometry", kPump, "--json", "--no-such-option"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
  const nlohmann::json j = nlohmann::json::parse(r.err);
  EXPECT_EQ(j["error"]["kind"], "bad_input");
  EXPECT_EQ(j["error"]["exit_code"], 2);
  EXPECT_NE(j["error"]["message"].get<std::string>().find("--no-such-option"), std::string::npos);
}

TEST(CliMain, QuietAndVerboseAreAcceptedBeforeAndAfterTheCommand) {
  const RunResult plain = run_vdvp({"geometry", kPump, "--json"});
  ASSERT_EQ(plain.exit_code, 0) << describe(plain);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"-q", "geometry", kPump, "--json"},
        {"--quiet", "geometry", kPump, "--json"},
        {"geometry", kPump, "--json", "-q"},
        {"geometry", kPump, "--json", "--quiet"}}) {
    const RunResult r = run_vdvp(args);
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    EXPECT_EQ(r.out, plain.out) << "quiet changes nothing on stdout";
    EXPECT_TRUE(r.err.empty()) << describe(r);
  }
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"-v", "geometry", kPump, "--json"},
        {"geometry", kPump, "--json", "--verbose"}}) {
    const RunResult r = run_vdvp(args);
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    EXPECT_EQ(r.out, plain.out) << "verbose changes nothing on stdout";
    // One closing line naming the command, its input file and the elapsed time.
    EXPECT_TRUE(
        std::regex_search(r.err, std::regex("^vdvp: geometry \\(inputs: .*reference\\.json\\) "
                                            "exit 0 in [0-9.e-]+ s\n$")))
        << describe(r);
  }
  // Nested subcommands take them too.
  const RunResult h = run_vdvp({"fit", "spring", "--help"});
  EXPECT_NE(h.out.find("--quiet"), std::string::npos) << describe(h);
  EXPECT_NE(h.out.find("--verbose"), std::string::npos) << describe(h);
}

TEST(CliMain, QuietSweepHasNoProgressOrSummary) {
  const TempDir dir;
  const std::string study = source_path("studies/doe/sensitivity.json");
  setenv("VDVP_TEST_EVALUATOR", "synthetic", 1);  // cheap deterministic cases (results/README.md)
  const RunResult loud =
      run_vdvp({"sweep", study, "--db", dir.file("a.sqlite"), "--progress", "plain"});
  const RunResult quiet =
      run_vdvp({"-q", "sweep", study, "--db", dir.file("b.sqlite"), "--progress", "plain"});
  unsetenv("VDVP_TEST_EVALUATOR");
  ASSERT_EQ(loud.exit_code, 0) << describe(loud);
  ASSERT_EQ(quiet.exit_code, 0) << describe(quiet);
  EXPECT_FALSE(loud.err.empty()) << "the summary line without -q";
  EXPECT_TRUE(quiet.err.empty()) << describe(quiet);
}

}  // namespace
}  // namespace vdvp::cli::testing
