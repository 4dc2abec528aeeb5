#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "common/error.hpp"
#include "results/writer.hpp"
#include "tests/results/temp_dir.hpp"

namespace vdvp::results {
namespace {

using namespace testing;

TEST(Writer, FullBatchesThenAFinalPartialOneOnClose) {
  TempDir dir;
  Store s(dir.file("w.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(95), {});
  WriterOptions opt;
  opt.batch_size = 10;
  opt.max_delay_ms = 60000;  // only full batches, or close, trigger a commit
  Writer w(s, p.run_id, opt);
  for (const auto& t : p.todo) {
    w.started(t.case_id);
    w.submit(done_result(t.case_id, static_cast<double>(t.index)));
  }
  w.close();
  const WriterStats st = w.stats();
  EXPECT_EQ(st.results, 95);
  EXPECT_EQ(st.started, 95);
  EXPECT_EQ(st.transactions, 10);  // 9 x 10 + 1 x 5
  EXPECT_EQ(s.study("demo").status_counts.at("done"), 95);
  EXPECT_EQ(s.db().scalar_int("SELECT count(*) FROM scalars"), 190);
  auto rows = s.select_scalars("demo", {"x", "z"});
  ASSERT_EQ(rows.size(), 95u);
  for (const auto& r : rows) EXPECT_EQ(r.values.at("z"), r.values.at("x") * r.values.at("x"));
}

TEST(Writer, ALoneResultIsCommittedWithoutWaitingForABatch) {
  TempDir dir;
  Store s(dir.file("w.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(3), {});
  WriterOptions opt;
  opt.batch_size = 1000;
  opt.max_delay_ms = 20;
  Writer w(s, p.run_id, opt);
  w.submit(done_result(p.todo[0].case_id, 0));
  StoreOptions ro;
  ro.read_only = true;
  Store reader(dir.file("w.db"), ro);
  bool seen = false;
  for (int i = 0; i < 500 && !seen; ++i) {  // generous: up to 10 s on a loaded machine
    seen = reader.study("demo").status_counts.at("done") == 1;
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(seen);
  w.close();
}

TEST(Writer, AFailingBatchIsRolledBackWholeAndReported) {
  TempDir dir;
  Store s(dir.file("w.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(3), {});
  WriterOptions opt;
  opt.batch_size = 3;
  opt.max_delay_ms = 60000;
  Writer w(s, p.run_id, opt);
  w.submit(done_result(p.todo[0].case_id, 0));
  w.submit(done_result(99999, 1));  // no such case
  w.submit(done_result(p.todo[2].case_id, 2));
  EXPECT_THROW(w.close(), StoreError);
  EXPECT_EQ(s.study("demo").status_counts.at("done"), 0);  // all or nothing
  EXPECT_THROW(w.submit(done_result(p.todo[1].case_id, 1)), StoreError);
}

TEST(Writer, ReadersAreNotBlockedByAnOpenWriteTransaction) {
  TempDir dir;
  const std::string path = dir.file("w.db");
  {
    Store s(path);
    RunPlan p = s.begin_run(make_spec(), make_cases(2), {});
    s.write_batch(p.run_id, {}, {done_result(p.todo[0].case_id, 0)});
  }
  Db writer(path, SQLITE_OPEN_READWRITE);
  writer.exec("BEGIN IMMEDIATE; UPDATE cases SET status='done' WHERE idx=1;");
  StoreOptions ro;
  ro.read_only = true;
  ro.busy_timeout_ms = 0;  // would fail at once if blocked
  Store reader(path, ro);
  EXPECT_EQ(reader.study("demo").status_counts.at("done"), 1);  // the committed snapshot
  writer.exec("COMMIT");
  EXPECT_EQ(reader.study("demo").status_counts.at("done"), 2);
}

TEST(Writer, OptionsAreValidated) {
  WriterOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.batch_size = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("batch_size"), std::string::npos);
  o = {};
  o.max_queued = 1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_queued"), std::string::npos);
}

// Long cases deliver no result for a while: the writer renews the run's lease on its own.
TEST(Writer, RenewsTheHeartbeatWhileNoResultArrives) {
  TempDir dir;
  Store s(dir.file("w.db"));
  RunPlan p = s.begin_run(make_spec(), make_cases(1), {});
  s.db().exec("UPDATE runs SET heartbeat_at='2000-01-01T00:00:00.000Z'");
  Store reader(dir.file("w.db"), {.read_only = true});
  WriterOptions opt;
  opt.heartbeat_ms = 5;
  Writer w(s, p.run_id, opt);
  bool renewed = false;
  for (int i = 0; i < 2000 && !renewed; ++i) {  // polls; no timing is asserted
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    renewed = reader.db().scalar_int("SELECT heartbeat_at > '2020' FROM runs") == 1;
  }
  w.close();
  EXPECT_TRUE(renewed);
  EXPECT_GE(w.stats().heartbeats, 1);
  EXPECT_EQ(w.stats().transactions, 0);
  WriterOptions bad;
  bad.heartbeat_ms = 0;
  EXPECT_THROW(Writer(s, p.run_id, bad), InputError);
}

}  // namespace
}  // namespace vdvp::results
