#include <gtest/gtest.h>

#include "fits/study_dataset.hpp"
#include "fits/surrogate.hpp"
#include "tests/support.hpp"

namespace vdvp::fits {
namespace {

using test_support::error_of;

results::StudySpec spec(const std::string& name) {
  results::StudySpec s;
  s.name = name;
  s.definition = "{\"name\":\"" + name + "\"}";
  s.factor_columns = {"speed_rpm", "p_out_bar", "beta_deg"};
  s.model_version = "test-model-1";
  return s;
}

std::vector<results::CaseSpec> cases(int n) {
  std::vector<results::CaseSpec> out;
  for (int i = 0; i < n; ++i) {
    results::CaseSpec c;
    c.index = i;
    c.key = std::string(63, 'b') + std::to_string(i);
    c.params = "{\"i\":" + std::to_string(i) + "}";
    c.factors = {{"speed_rpm", 1000.0 + 500 * i}, {"p_out_bar", 2.0 + i}, {"beta_deg", 5.6}};
    out.push_back(c);
  }
  return out;
}

results::CaseResult done(int64_t id, int i, bool with_q) {
  results::CaseResult r;
  r.case_id = id;
  r.scalars = {{"m1_mean_nm", -1.0 - i}, {"m1_amplitude_nm", 0.5 + i}};
  if (with_q) r.scalars.push_back({"q_a_mean_lpm", 30.0 + i});
  return r;
}

// Five cases: 0 and 1 done, 2 failed, 3 done without q_a_mean_lpm, 4 pending.
void fill(results::Store& store) {
  const auto plan = store.begin_run(spec("doe"), cases(5), {});
  results::CaseResult failed;
  failed.case_id = plan.todo[2].case_id;
  failed.status = "failed";
  failed.exit_class = "solver_failure";
  failed.error = "boom";
  store.write_batch(plan.run_id, {},
                    {done(plan.todo[0].case_id, 0, true), done(plan.todo[1].case_id, 1, true),
                     failed, done(plan.todo[3].case_id, 3, false)});
  store.finish_run(plan.run_id, true, 3, 1);
}

TEST(StudyDataset, UsableDoneCasesBecomeRowsAndTheRestIsCounted) {
  const test_support::TempDir dir;
  results::Store store(dir.file("r.db"));
  fill(store);
  std::vector<std::string> warnings;
  const Dataset d = study_dataset(store, "doe", &warnings);
  ASSERT_EQ(d.rows(), 2);
  EXPECT_EQ(d.names, surrogate_columns());
  EXPECT_EQ(d.column("speed_rpm"), (std::vector<double>{1000.0, 1500.0}));
  EXPECT_EQ(d.column("p_out_bar"), (std::vector<double>{2.0, 3.0}));
  EXPECT_EQ(d.column("m1_mean_nm"), (std::vector<double>{-1.0, -2.0}));
  EXPECT_EQ(d.column("q_a_mean_lpm"), (std::vector<double>{30.0, 31.0}));
  ASSERT_EQ(d.case_ids.size(), 2u);
  EXPECT_NE(d.row_where[1].find("study 'doe' case " + std::to_string(d.case_ids[1]) +
                                " (key bbbbbbbbbbbb)"),
            std::string::npos)
      << d.row_where[1];
  EXPECT_EQ(d.source, dir.file("r.db") + ": study 'doe'");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("study 'doe': 2 of 5 cases usable (3 done;"), std::string::npos)
      << warnings[0];
}

TEST(StudyDataset, AbsentStudyOrNoUsableCaseIsInputError) {
  const test_support::TempDir dir;
  results::Store store(dir.file("r.db"));
  fill(store);
  std::vector<std::string> warnings;
  EXPECT_THROW(study_dataset(store, "nope", &warnings), InputError);
  // Registered, nothing run: keys no other study has done (the result cache would copy them).
  auto fresh = cases(2);
  for (auto& c : fresh) c.key[0] = 'c';
  store.begin_run(spec("empty"), fresh, {});
  const auto msg = error_of([&] { study_dataset(store, "empty", &warnings); });
  EXPECT_NE(msg.find("study 'empty': no done cases with speed_rpm, p_out_bar, beta_deg"),
            std::string::npos)
      << msg;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("0 of 2 cases usable"), std::string::npos) << warnings[0];
}

}  // namespace
}  // namespace vdvp::fits
