// The man page and bash completion generated from the CLI options (cli/cmd_docs.cpp): written
// next to the binary by the build, naming every subcommand, and the completion works in bash.
#include <gtest/gtest.h>

#include <cstdio>

#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

const std::string kMan = (std::filesystem::path(VDVP_BINARY_DIR) / "cli" / "vdvp.1").string();
const std::string kBash = (std::filesystem::path(VDVP_BINARY_DIR) / "cli" / "vdvp.bash").string();

// The visible top-level commands, as `vdvp --help` lists them.
std::vector<std::string> commands_from_help() {
  const RunResult r = run_vdvp({"--help"});
  std::vector<std::string> names;
  const size_t at = r.out.find("Subcommands:");
  std::istringstream lines(r.out.substr(at == std::string::npos ? r.out.size() : at));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string w;
    if (words >> w) names.push_back(w);
  }
  return names;
}

TEST(CliDocs, HelpListsTheCommandsButNotTheHiddenDocsStep) {
  const std::vector<std::string> names = commands_from_help();
  for (const char* c : {"simulate", "sweep", "geometry", "fit", "cases", "export"})
    EXPECT_NE(std::find(names.begin(), names.end(), c), names.end()) << c;
  EXPECT_EQ(std::find(names.begin(), names.end(), "internal-docs"), names.end());
}

TEST(CliDocs, ManPageIsGeneratedAndNamesEverySubcommand) {
  const std::string man = read_text(kMan);
  ASSERT_FALSE(man.empty()) << kMan << " missing: the vdvp build writes it";
  EXPECT_EQ(man.rfind(".TH VDVP 1", 0), 0u);
  ASSERT_GE(commands_from_help().size(), 6u);
  for (const std::string& c : commands_from_help()) {
    std::string roff;  // roff writes a hyphen as "\-" (size-valve)
    for (char ch : c) roff += ch == '-' ? std::string("\\-") : std::string(1, ch);
    EXPECT_NE(man.find(".SS \"vdvp " + roff + "\""), std::string::npos) << c;
  }
  for (const char* c : {"vdvp fit surrogate", "vdvp fit spring", "vdvp fit leakage"})
    EXPECT_NE(man.find(std::string(".SS \"") + c + "\""), std::string::npos) << c;
  for (const char* o :
       {"\\-\\-version", "\\-\\-quiet", "\\-\\-verbose", "\\-\\-db", "\\-\\-profile"})
    EXPECT_NE(man.find(o), std::string::npos) << o;
  EXPECT_EQ(man.find("internal"), std::string::npos);
  // The build's file is what the binary writes now.
  const RunResult r = run_vdvp({"internal-docs", "man"});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, man);
}

// Runs the completion function in bash for the words typed so far; returns COMPREPLY.
std::string complete(const std::string& words) {
  const TempDir dir;
  write_text(dir.file("c.sh"), "source '" + kBash + "'\nCOMP_WORDS=(" + words +
                                   ")\nCOMP_CWORD=$((${#COMP_WORDS[@]} - 1))\n_vdvp\n"
                                   "printf '%s\\n' \"${COMPREPLY[@]}\"\n");
  std::string out;
  FILE* p = popen(("cd '" + dir.path().string() + "' && bash c.sh").c_str(), "r");
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  if (p) pclose(p);
  return out;
}

TEST(CliDocs, BashCompletionIsGeneratedAndCompletesEverySubcommand) {
  const std::string bash = read_text(kBash);
  ASSERT_FALSE(bash.empty()) << kBash << " missing: the vdvp build writes it";
  EXPECT_NE(bash.find("complete -o filenames -F _vdvp vdvp"), std::string::npos);
  const std::string top = complete("vdvp ''");
  ASSERT_GE(commands_from_help().size(), 6u);
  for (const std::string& c : commands_from_help())
    EXPECT_NE(top.find(c + "\n"), std::string::npos) << c << " not offered:\n" << top;
  EXPECT_EQ(top.find("internal-docs"), std::string::npos) << top;
  EXPECT_EQ(complete("vdvp sim"), "simulate\n");  // "si" is also size-valve's prefix
  const std::string fit = complete("vdvp fit ''");
  for (const char* c : {"surrogate\n", "spring\n", "leakage\n"})
    EXPECT_NE(fit.find(c), std::string::npos) << fit;
  const std::string opts = complete("vdvp simulate case.json --p");
  EXPECT_NE(opts.find("--profile\n"), std::string::npos) << opts;
  EXPECT_EQ(opts.find("--points"), std::string::npos) << "fit's option offered to simulate";
}

}  // namespace
}  // namespace vdvp::cli::testing
