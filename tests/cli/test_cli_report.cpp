// vdvp report and vdvp plot: the report of a tiny sweep (one case failing) with the control
// sections over a short window of the shipped cycle; every figure a PNG of the manifest's size
// with unit-carrying axis labels; the page opened in headless Chromium with no script, console or
// image error, and a screenshot taken; empty, foreign and missing databases exit 2; plot kinds
// as PNG and SVG.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <set>

#include "results/store.hpp"
#include "tests/cli/cli_runner.hpp"

namespace vdvp::cli::testing {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Width and height of a PNG from its IHDR chunk (bytes 16..23, big-endian); {0, 0} if not PNG.
std::pair<int, int> png_size(const std::string& path) {
  const std::string b = read_text(path);
  if (b.size() < 24 || b.compare(1, 3, "PNG") != 0) return {0, 0};
  auto be = [&](size_t o) {
    return (static_cast<unsigned char>(b[o]) << 24) | (static_cast<unsigned char>(b[o + 1]) << 16) |
           (static_cast<unsigned char>(b[o + 2]) << 8) | static_cast<unsigned char>(b[o + 3]);
  };
  return {static_cast<int>(be(16)), static_cast<int>(be(20))};
}

// A label carries its unit as "[unit]" (dimensionless: "[-]").
bool has_unit(const std::string& label) {
  return std::regex_search(label, std::regex(R"(\[[^\]]+\])"));
}

// Runs a shell command with a time limit; returns its exit code.
int shell(const std::string& cmd, int timeout_s = 120) {
  const int rc = std::system(("timeout " + std::to_string(timeout_s) + " " + cmd).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

// The Table 2 point with a step budget and a revolution limit the study's factors can change.
json tiny_base() {
  json c = read_json(source_path("studies/cases/table2.json"));
  c["pump"] = source_path("studies/pumps/reference.json");
  c["model"] = {{"run", {{"max_steps", 2000000}, {"steady_tol", 1e-3}, {"max_revolutions", 8}}}};
  return c;
}

// One at a time around the Table 2 point: 2x speed (done), and two cases that fail when
// evaluated, with the reasons the report must show (a step budget of 1000 steps, and a steady
// tolerance that 8 revolutions cannot reach).
json tiny_study(const std::string& base) {
  return {{"name", "tiny"},
          {"description", "test_cli_report: Table 2 point, 2x speed, two failing cases"},
          {"base_case", base},
          {"factors", json::array({{{"path", "operating_point.speed_rpm"},
                                    {"levels", {3000}},
                                    {"labels", {"Higher Pump Speed"}}},
                                   {{"path", "model.run.max_steps"},
                                    {"levels", {1000}},
                                    {"labels", {"Step Budget Too Small"}}},
                                   {{"path", "model.run.steady_tol"},
                                    {"levels", {1e-12}},
                                    {"labels", {"Unreachable Steady Tolerance"}}}})},
          {"design", {{"type", "one_at_a_time"}, {"base_label", "Baseline"}}}};
}

// One sweep of the tiny study (run_); the report of it goes to out_.
class CliReport : public SharedRunSuite<CliReport> {
 public:
  static RunResult run(const TempDir& dir) {
    db_ = dir.file("tiny.db");
    out_ = dir.file("report");
    write_json(dir.file("tiny-base.json"), tiny_base());
    write_json(dir.file("tiny.json"), tiny_study(dir.file("tiny-base.json")));
    return run_vdvp({"sweep", dir.file("tiny.json"), "--db", db_, "-q"}, 120);
  }

 protected:
  static inline std::string db_, out_;
};

TEST_F(CliReport, SweepHasFailedCases) {
  // Exit 3: the sweep completed but cases failed (results/README.md).
  EXPECT_EQ(run_->exit_code, 3) << describe(*run_);
}

// The page and every figure of the manifest: PNGs of the manifest's size, axes with units.
void check_figures(const std::string& out_dir, const RunResult& report) {
  const std::string page = (fs::path(out_dir) / "index.html").string();
  EXPECT_NE(report.out.find(page), std::string::npos) << "prints the page's path\n"
                                                      << describe(report);
  const json man = read_json((fs::path(out_dir) / "figures.json").string());
  std::set<std::string> ids;
  for (const json& f : man.at("figures")) {
    const std::string id = f.at("id"), file = (fs::path(out_dir) / f.at("file").get<std::string>());
    ids.insert(id);
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_GT(fs::file_size(file), 10000u) << id << ": a drawn figure, not an empty canvas";
    const auto [w, h] = png_size(file);
    EXPECT_EQ(w, f.at("width_px").get<int>()) << id;
    EXPECT_EQ(h, f.at("height_px").get<int>()) << id;
    EXPECT_TRUE(w == 1000 || w == 1300 || w == 700) << id << " is " << w << " px wide";
    ASSERT_FALSE(f.at("axes").empty()) << id;
    // Every labelled axis carries a unit; a categorical x axis (the time-share bars) names
    // its categories instead. Axes sharing x leave the label to the bottom one.
    for (const json& ax : f.at("axes")) {
      const std::string xl = ax.at("xlabel"), yl = ax.at("ylabel");
      if (ax.at("x_categorical").get<bool>()) {
        EXPECT_FALSE(xl.empty()) << id;
      } else if (!xl.empty()) {
        EXPECT_TRUE(has_unit(xl)) << id << " x axis: '" << xl << "'";
      }
      EXPECT_TRUE(has_unit(yl)) << id << " y axis: '" << yl << "'";
    }
    // Every figure has at least one labelled x axis (shared axes label the bottom one).
    bool any_x = false;
    for (const json& ax : f.at("axes"))
      any_x = any_x || !ax.at("xlabel").get<std::string>().empty();
    EXPECT_TRUE(any_x) << id;
    EXPECT_NE(read_text(page).find("src=\"" + f.at("file").get<std::string>() + "\""),
              std::string::npos)
        << id << " is on the page";
  }
  for (const char* want :
       {"pressure-tiny", "qa-tiny", "m1-tiny", "bode", "pole-zero", "step", "duty-cycle",
        "flow-gain", "responses", "tracking", "spool", "spool-shares", "schedules"})
    EXPECT_TRUE(ids.count(want)) << "figure " << want << " missing; notes: " << man.at("notes");
  EXPECT_FALSE(ids.count("parity")) << "no fit in the database: no parity plot";
  EXPECT_FALSE(ids.count("sizing")) << "no sizing result: no trade-off plot";
}

// Failed cases with reasons, notes for missing data, reference marks, provenance.
void check_page(const std::string& out_dir) {
  const std::string html = read_text((fs::path(out_dir) / "index.html").string());
  const json man = read_json((fs::path(out_dir) / "figures.json").string());
  // The failing case with its reason as the database stores it.
  EXPECT_NE(html.find("Step Budget Too Small"), std::string::npos);
  EXPECT_NE(html.find("<td>failed</td>"), std::string::npos);
  EXPECT_NE(html.find("solver_failure"), std::string::npos);
  EXPECT_NE(html.find("step budget of 1000 steps exhausted"), std::string::npos);
  EXPECT_NE(html.find("no periodic steady state after 8 revolutions"), std::string::npos);
  // Missing data are notes, not empty figures.
  const std::string notes = man.at("notes").dump();
  EXPECT_NE(notes.find("No surrogate fit"), std::string::npos) << notes;
  EXPECT_NE(notes.find("No valve-sizing result"), std::string::npos) << notes;
  EXPECT_NE(html.find("RECONSTRUCTED"), std::string::npos);
  EXPECT_NE(html.find("1.84 Hz"), std::string::npos) << "the text's bandwidth as a reference";
  // Table 3 style: the two done cases' flows, and the provenance block.
  EXPECT_NE(html.find("Higher Pump Speed"), std::string::npos);
  const RunResult v = run_vdvp({"--version", "--json"});
  const std::string sha = json::parse(v.out).at("git_sha");
  EXPECT_NE(html.find(sha.substr(0, 12)), std::string::npos) << "git SHA in the provenance";
  EXPECT_NE(html.find("steps / RHS / Jacobians"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos) << "no network resource";
  EXPECT_EQ(html.find("https://"), std::string::npos) << "no network resource";
}

// The page in headless Chromium: the page's own probe (report.py, ERROR_PROBE_*) records
// window errors, console.error calls and undecoded images into #vdvp-status, which --dump-dom
// prints after load; then a screenshot of the page.
void check_in_chromium(const std::string& out_dir, const TempDir& dir) {
  ASSERT_EQ(shell("sh -c 'command -v chromium' >/dev/null"), 0)
      << "chromium is not installed (bash scripts/install-deps.sh)";
  const std::string page = "file://" + (fs::path(out_dir) / "index.html").string();
  const std::string dom = dir.file("dom.html"), shot = dir.file("screenshot.png");
  const std::string flags =
      "--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run "
      "--user-data-dir=" +
      dir.file("chromium-profile") + " --virtual-time-budget=10000 ";
  ASSERT_EQ(shell("chromium " + flags + "--dump-dom " + page + " > " + dom + " 2>/dev/null"), 0);
  const std::string d = read_text(dom);
  const std::smatch m = [&] {
    std::smatch mm;
    std::regex_search(d, mm, std::regex(R"(<pre id="vdvp-status"[^>]*>)"));
    return mm;
  }();
  ASSERT_FALSE(m.empty()) << d.substr(0, 2000);
  const std::string tag = m.str();
  EXPECT_NE(tag.find("data-loaded=\"1\""), std::string::npos) << tag;
  EXPECT_NE(tag.find("data-errors=\"0\""), std::string::npos)
      << tag << "\n"
      << d.substr(m.position() + m.length(), 2000);
  const json man = read_json((fs::path(out_dir) / "figures.json").string());
  EXPECT_NE(tag.find("data-images=\"" + std::to_string(man.at("figures").size()) + "\""),
            std::string::npos)
      << tag;
  ASSERT_EQ(shell("chromium " + flags + "--hide-scrollbars --window-size=1280,2400 --screenshot=" +
                  shot + " " + page + " >/dev/null 2>&1"),
            0);
  const auto [w, h] = png_size(shot);
  EXPECT_EQ(w, 1280);
  EXPECT_EQ(h, 2400);
  EXPECT_GT(fs::file_size(shot), 50000u) << "the screenshot shows the page, not a blank";
  // Kept for a look by hand: VDVP_REPORT_SCREENSHOT=path.
  if (const char* keep = std::getenv("VDVP_REPORT_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}

// One report (it is the slow part: three duty runs and a dozen figures), checked three ways.
// The control sections run over 16.5-19 s of the shipped cycle: the Fig. 73-like step at 17 s
// (its metrics need the run to reach the next event at 19 s).
TEST_F(CliReport, ReportOfATinyStudyAndTheShippedCycle) {
  const RunResult report = run_vdvp(
      {"report", "--db", db_, "--out", out_, "--duty-from", "16.5", "--duty-to", "19"}, 300);
  ASSERT_EQ(report.exit_code, 0) << describe(report);
  {
    SCOPED_TRACE("figures");
    check_figures(out_, report);
  }
  {
    SCOPED_TRACE("page");
    check_page(out_);
  }
  {
    SCOPED_TRACE("chromium");
    check_in_chromium(out_, *dir_);
  }
}

// A sizing dir as `vdvp size-valve --curves-dir DIR` leaves it (the two curve CSVs of
// studies/sizing.cpp and sizing.json), constructed here: no sizing is run. The curve paths in the
// JSON point elsewhere, so the report finds the CSVs by name in DIR.
void write_sizing_dir(const TempDir& dir, const std::string& sdir) {
  fs::create_directories(sdir);
  write_text(sdir + "/size-valve-t-least-bandwidth.csv",
             "rated_flow_lpm_at_5bar,flow_gain_lpm_per_bar,least_small_signal_bandwidth_hz,"
             "bandwidth_hz_100,bandwidth_hz_50,slew_limit_strokes_per_s,feasible\n"
             "10,2,nan,nan,nan,nan,0\n15,3,30,27,75,nan,1\n20,4,22,19.8,55,nan,1\n"
             "25,5,18,16.2,45,nan,1\n");
  write_text(sdir + "/size-valve-t-response-vs-bandwidth.csv",
             "small_signal_bandwidth_hz,bandwidth_hz_100,bandwidth_hz_50,response_time_median_s,"
             "feasible,worst_normalised_violation\n"
             "5,4.5,12.5,0.3,0,0.5\n20,18,50,0.1,1,-0.1\n40,36,100,0.08,1,-0.2\n");
  const json bind = {{"name", "rise_time"},   {"event", 3},   {"event_label", "fill 1"},
                     {"scenario", "nominal"}, {"value", 0.1}, {"limit", 0.12},
                     {"unit", "s"},           {"met", true},  {"missed_by", 0}};
  write_json(sdir + "/sizing.json",
             {{"study", "t"},
              {"objective", "lexicographic"},
              {"feasible", true},
              {"flow_gain_lpm_per_bar", 4.0},
              {"rated_flow_lpm_at_5bar", 20.0},
              {"bandwidth_hz_100", 19.8},
              {"bandwidth_hz_50", 55.0},
              {"response_time_s", 0.1},
              {"binding_constraint", bind},
              {"robust",
               {{"feasible", true},
                {"flow_gain_lpm_per_bar", 5.0},
                {"rated_flow_lpm_at_5bar", 25.0},
                {"bandwidth_hz_100", 16.2},
                {"bandwidth_hz_50", 45.0},
                {"response_time_s", 0.09},
                {"binding_constraint", bind}}},
              {"requirement",
               {{"flow_gain_lpm_per_bar", 3.1},
                {"rated_flow_lpm_at_5bar", 14.0},
                {"governing_label", "fill 1"}}},
              {"nlp_bound", {{"rated_flow_lpm_at_5bar", 11.0}}},
              {"dissertation",
               {{"flow_gain_lpm_per_bar", 5.0},
                {"rated_flow_lpm_at_5bar", 25.0},
                {"bandwidth_hz_100", 20.0},
                {"bandwidth_hz_50", 60.0}}},
              {"evaluations", 12},
              {"verified_full_model", true},
              {"curves",
               {{"least_bandwidth_vs_flow_gain", dir.file("gone/size-valve-t-least-bandwidth.csv")},
                {"response_time_vs_bandwidth",
                 dir.file("gone/size-valve-t-response-vs-bandwidth.csv")}}}});
}

// The sizing section draws both curves with the answers marked, and tabulates them.
TEST_F(CliReport, SizingCurvesWithTheAnswersMarked) {
  const std::string sdir = dir_->file("sizing"), out = dir_->file("report-sizing");
  write_sizing_dir(*dir_, sdir);
  const RunResult report =
      run_vdvp({"report", "--db", db_, "--out", out, "--no-control", "--sizing", sdir}, 120);
  ASSERT_EQ(report.exit_code, 0) << describe(report);
  const json man = read_json((fs::path(out) / "figures.json").string());
  const json* fig = nullptr;
  for (const json& f : man.at("figures"))
    if (f.at("id") == "sizing") fig = &f;
  ASSERT_NE(fig, nullptr) << man.dump(1);
  const std::string file = (fs::path(out) / fig->at("file").get<std::string>()).string();
  EXPECT_GT(fs::file_size(file), 10000u);
  EXPECT_EQ(png_size(file), (std::pair<int, int>{1000, 500}));
  ASSERT_EQ(fig->at("axes").size(), 2u) << "both trade-off curves";
  EXPECT_NE(fig->at("axes")[0].at("xlabel").get<std::string>().find("[(L/min)/bar]"),
            std::string::npos);
  EXPECT_NE(fig->at("axes")[0].at("ylabel").get<std::string>().find("[Hz]"), std::string::npos);
  EXPECT_NE(fig->at("axes")[1].at("xlabel").get<std::string>().find("[Hz]"), std::string::npos);
  EXPECT_NE(fig->at("axes")[1].at("ylabel").get<std::string>().find("[ms]"), std::string::npos);
  const std::string html = read_text((fs::path(out) / "index.html").string());
  for (const char* row : {"<td>nominal</td><td>4.000</td><td>20.000</td>",
                          "<td>robust</td><td>5.000</td><td>25.000</td>",
                          "<td>8.1-8.4 requirement</td><td>3.100</td>",
                          "<td>NLP bound (Ipopt)</td><td>2.200</td><td>11.000</td>",
                          "<td>dissertation</td><td>5.000</td><td>25.000</td><td>20.0</td>"})
    EXPECT_NE(html.find(row), std::string::npos) << row;
  EXPECT_EQ(man.at("notes").dump().find("valve-sizing"), std::string::npos) << man.at("notes");
}

TEST(CliReportBadInput, EmptyForeignAndMissingDatabasesExit2) {
  const TempDir dir;
  const std::string out = dir.file("out");
  const std::string empty = dir.file("empty.db");
  write_text(empty, "");
  RunResult r = run_vdvp({"report", "--db", empty, "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find(empty), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("empty file"), std::string::npos) << describe(r);

  const std::string foreign = dir.file("foreign.db");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(db, "CREATE TABLE t(x); INSERT INTO t VALUES(1);", nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);
  r = run_vdvp({"report", "--db", foreign, "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("not a vdvp results database"), std::string::npos) << describe(r);

  // A vdvp database with no study in it (created by the store, as a sweep would).
  const std::string fresh = dir.file("fresh.db");
  { const results::Store store(fresh); }
  r = run_vdvp({"report", "--db", fresh, "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("without any study"), std::string::npos) << describe(r);

  r = run_vdvp({"report", "--db", dir.file("missing.db"), "--out", out});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << describe(r);
  EXPECT_FALSE(fs::exists(out)) << "nothing written for bad input";
}

TEST_F(CliReport, UnknownStudyAndBadWindowExit2) {
  RunResult r = run_vdvp({"report", "--db", db_, "--out", dir_->file("r2"), "--study", "nope"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("no study named 'nope'"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("tiny"), std::string::npos) << "names what the database holds";
  r = run_vdvp({"report", "--db", db_, "--out", dir_->file("r3"), "--duty-to", "-1"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("--duty-to"), std::string::npos) << describe(r);
}

TEST_F(CliReport, PlotKindsAsPngAndSvg) {
  const std::string prof = dir_->file("profile.csv");
  RunResult r = run_vdvp({"simulate", source_path("studies/cases/table2.json"), "--profile", prof});
  ASSERT_EQ(r.exit_code, 0) << describe(r);

  const std::string png = dir_->file("pressure.png");
  r = run_vdvp({"plot", "pressure", "--csv", prof, "--out", png});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(png_size(png), (std::pair<int, int>{1000, 700}));

  // SVG keeps text as text: the axis labels with their units are in the file.
  const std::string svg = dir_->file("moment.svg");
  r = run_vdvp({"plot", "moment", "--csv", prof, "--out", svg});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string s = read_text(svg);
  EXPECT_NE(s.find("<svg"), std::string::npos);
  EXPECT_NE(s.find("moment [N m]"), std::string::npos);
  EXPECT_NE(s.find("from ODC at"), std::string::npos) << "angles from ODC at beta_max";
  EXPECT_NE(s.find("width=\"720pt\""), std::string::npos) << "10 in at 72 pt";

  // From a case in the database (re-simulated: the study stores no profiles), windows shaded.
  const std::string db_png = dir_->file("case1.png");
  r = run_vdvp(
      {"plot", "pressure", "--db", db_, "--study", "tiny", "--case", "1", "--out", db_png});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(png_size(db_png), (std::pair<int, int>{1000, 700}));
  r = run_vdvp(
      {"plot", "pressure", "--db", db_, "--study", "tiny", "--case", "2", "--out", db_png});
  EXPECT_EQ(r.exit_code, 2) << "case 2 failed: " << describe(r);
  EXPECT_NE(r.err.find("step budget"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("failed"), std::string::npos) << describe(r);

  const std::string bode = dir_->file("bode.svg");
  r = run_vdvp({"plot", "bode", "--out", bode});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(read_text(bode).find("frequency [Hz]"), std::string::npos);

  r = run_vdvp({"plot", "pressure", "--csv", prof, "--out", dir_->file("x.jpg")});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find(".png or .svg"), std::string::npos) << describe(r);
  r = run_vdvp({"plot", "pressure", "--csv", dir_->file("none.csv"), "--out", png});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("none.csv"), std::string::npos) << describe(r);
}

}  // namespace
}  // namespace vdvp::cli::testing
