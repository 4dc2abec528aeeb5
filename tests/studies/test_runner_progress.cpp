#include <gtest/gtest.h>

#include <sstream>

#include "studies/progress.hpp"

namespace vdvp::studies {
namespace {

TEST(Progress, LineShowsCountsRateAndEta) {
  ProgressSnapshot s;
  s.total = 120;
  s.skipped = 20;
  s.todo = 100;
  s.done = 48;
  s.failed = 2;
  s.elapsed_s = 4.0;
  EXPECT_EQ(progress_line(s, 10),
            "[#####-----] 50/100 | 48 done, 2 failed, 20 skipped | 12.5 cases/s | ETA 4s");
  EXPECT_EQ(progress_line(s, 0), "50/100 | 48 done, 2 failed, 20 skipped | 12.5 cases/s | ETA 4s");
  s.done = 98;
  EXPECT_EQ(progress_line(s, 0), "100/100 | 98 done, 2 failed, 20 skipped | 25.0 cases/s | 4s");
  s.done = s.failed = 0;
  EXPECT_NE(progress_line(s, 0).find("ETA ?"), std::string::npos);
}

TEST(Progress, Durations) {
  EXPECT_EQ(format_duration(42.4), "42s");
  EXPECT_EQ(format_duration(185), "3m05s");
  EXPECT_EQ(format_duration(7625), "2h07m");
}

TEST(Progress, PlainModePrintsAFinalLineAndQuietNothing) {
  std::ostringstream out;
  ProgressOptions o;
  o.mode = ProgressMode::plain;
  o.out = &out;
  {
    Progress p("demo", 3, 0, 3, o);
    p.case_finished(true);
    p.case_finished(false);
    p.stop(true);
  }
  EXPECT_EQ(out.str().substr(0, 27), "demo 2/3 | 1 done, 1 failed");
  EXPECT_NE(out.str().find("interrupted\n"), std::string::npos);
  EXPECT_EQ(out.str().find('\r'), std::string::npos);

  std::ostringstream live_out;
  o.mode = ProgressMode::live;
  o.out = &live_out;
  { Progress p("demo", 1, 0, 1, o); }
  EXPECT_EQ(live_out.str().front(), '\r');
  EXPECT_EQ(live_out.str().back(), '\n');

  std::ostringstream quiet_out;
  o.mode = ProgressMode::quiet;
  o.out = &quiet_out;
  { Progress p("demo", 1, 0, 1, o); }
  EXPECT_TRUE(quiet_out.str().empty());
}

}  // namespace
}  // namespace vdvp::studies
