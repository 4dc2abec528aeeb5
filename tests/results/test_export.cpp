#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "common/error.hpp"
#include "results/export.hpp"
#include "tests/results/temp_dir.hpp"

namespace vdvp::results {
namespace {

using namespace testing;

class Export : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = std::make_unique<Store>(dir_.file("e.db"));
    RunPlan p = store_->begin_run(make_spec(), make_cases(3), {});
    CaseResult a = done_result(p.todo[0].case_id, 0.1);
    CaseResult b;
    b.case_id = p.todo[1].case_id;
    b.status = "failed";
    b.exit_class = "bad_input";
    b.error = "bad \"point\", see log\nline 2";
    store_->write_batch(p.run_id, {}, {a, b});
  }
  TempDir dir_;
  std::unique_ptr<Store> store_;
};

TEST_F(Export, CsvHasOneRowPerCaseWithRoundTripNumbers) {
  std::ostringstream out;
  ExportOptions opt;
  opt.timing = false;
  export_csv(*store_, "demo", out, opt);
  const std::string expected =
      "index,key,status,exit_class,x,y,z,error\n"
      "0," +
      fake_key(0) +
      ",done,ok,0,0.2,0.010000000000000002,\n"
      "1," +
      fake_key(1) +
      ",invalid,bad_input,1,,,\"bad \"\"point\"\", see log\nline 2\"\n"  // an input error
      "2," +
      fake_key(2) + ",pending,,2,,,\n";
  EXPECT_EQ(out.str(), expected);
}

TEST(ExportPrecision, FactorsAndOperatingPointEchoesAtTheirGivenPrecision) {
  TempDir dir;
  Store store(dir.file("p.db"));
  StudySpec spec = make_spec("levels");
  spec.factor_columns = {"displacement_fraction"};
  std::vector<CaseSpec> cases = make_cases(1);
  cases[0].factors = {{"displacement_fraction", 0.6000000000000205}};
  RunPlan p = store.begin_run(spec, cases, {});
  CaseResult r = done_result(p.todo[0].case_id, 0);
  // An output echoing the operating point carries the integrator's rounding; a real output
  // keeps every digit.
  r.scalars = {{"beta_deg", 5.600000000000105}, {"q_a_mean_lpm", 35.28161948211431}};
  store.write_batch(p.run_id, {}, {r});
  std::ostringstream out;
  ExportOptions opt;
  opt.timing = false;
  export_csv(store, "levels", out, opt);
  EXPECT_EQ(out.str(),
            "index,key,status,exit_class,displacement_fraction,beta_deg,q_a_mean_lpm,error\n"
            "0," +
                fake_key(0) + ",done,ok,0.6,5.6,35.28161948211431,\n");
}

TEST_F(Export, CsvWithTimingAndStatusFilter) {
  std::ostringstream out;
  ExportOptions opt;
  opt.status = "done";
  export_csv(*store_, "demo", out, opt);
  EXPECT_EQ(out.str(),
            "index,key,status,exit_class,x,y,z,wall_time_s,attempts,error\n"
            "0," +
                fake_key(0) + ",done,ok,0,0.2,0.010000000000000002,0.001,1,\n");
}

TEST_F(Export, JsonArrayHasStatusKeyIndexFactorsAndScalars) {
  const nlohmann::json j = export_json(*store_, "demo");
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 3u);
  EXPECT_EQ(j[0]["index"], 0);
  EXPECT_EQ(j[0]["key"], fake_key(0));
  EXPECT_EQ(j[0]["status"], "done");
  EXPECT_EQ(j[0]["scalars"]["y"].get<double>(), 0.2);
  EXPECT_EQ(j[0]["factors"]["x"].get<double>(), 0.0);
  EXPECT_EQ(j[0]["solver"]["rhs_evals"], 20);
  EXPECT_EQ(j[1]["exit_class"], "bad_input");
  EXPECT_TRUE(j[2]["exit_class"].is_null());
  EXPECT_EQ(j[2]["attempts"], 0);
}

TEST_F(Export, UnknownStudyIsBadInput) {
  std::ostringstream out;
  EXPECT_THROW(export_csv(*store_, "nope", out), InputError);
}

TEST(FormatNumber, ShortestRoundTrip) {
  EXPECT_EQ(format_number(1500.0), "1500");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(1e-300), "1e-300");
  EXPECT_EQ(format_number(std::nan("")), "");
  const double x = 0.1 + 0.2;
  EXPECT_EQ(std::stod(format_number(x)), x);
}

}  // namespace
}  // namespace vdvp::results
