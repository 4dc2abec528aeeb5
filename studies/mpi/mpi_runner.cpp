// Master/worker protocol (tags below). A worker sends REQUEST whenever it has a free slot; the
// master answers WORK with a design index, or -1 when there is nothing left (or a stop was
// requested), after which the worker finishes what it holds and leaves. Each RESULT carries
// the design index (int64) followed by the CBOR outcome. Finally rank 0 broadcasts the
// summary so every rank returns (and exits with) the same code.
#include "studies/mpi_runner.hpp"

#include <mpi.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "common/error.hpp"

namespace vdvp::studies {
namespace {

constexpr int kTagRequest = 1;
constexpr int kTagWork = 2;
constexpr int kTagResult = 3;

enum SetupStatus : int64_t { kOk = 0, kInputError = 2, kOtherError = 1 };

// Broadcast of a status code and message from rank 0.
void bcast_status(int64_t& code, std::string& msg) {
  MPI_Bcast(&code, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  int64_t n = static_cast<int64_t>(msg.size());
  MPI_Bcast(&n, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  msg.resize(static_cast<size_t>(n));
  if (n > 0) MPI_Bcast(msg.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}

[[noreturn]] void throw_status(int64_t code, const std::string& msg) {
  if (code == kInputError) throw InputError("", msg);
  throw std::runtime_error(msg);
}

void bcast_summary(SweepSummary& s) {
  int64_t v[10] = {s.total,
                   s.skipped,
                   s.done,
                   s.failed,
                   s.interrupted ? 1 : 0,
                   s.signal,
                   s.failed_in_study,
                   s.pending_in_study,
                   s.transactions,
                   0};
  double d[2] = {s.wall_s, s.db_busy_s};
  MPI_Bcast(v, 10, MPI_INT64_T, 0, MPI_COMM_WORLD);
  MPI_Bcast(d, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  s.total = v[0];
  s.skipped = v[1];
  s.done = v[2];
  s.failed = v[3];
  s.interrupted = v[4] != 0;
  s.signal = static_cast<int>(v[5]);
  s.failed_in_study = v[6];
  s.pending_in_study = v[7];
  s.transactions = v[8];
  s.wall_s = d[0];
  s.db_busy_s = d[1];
}

void bcast_batch_summary(BatchSummary& s) {
  int64_t v[6] = {s.total, s.skipped, s.done, s.failed, s.interrupted ? 1 : 0, s.signal};
  MPI_Bcast(v, 6, MPI_INT64_T, 0, MPI_COMM_WORLD);
  MPI_Bcast(&s.wall_s, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  s.total = v[0];
  s.skipped = v[1];
  s.done = v[2];
  s.failed = v[3];
  s.interrupted = v[4] != 0;
  s.signal = static_cast<int>(v[5]);
}

// Workers hold no sink: outcomes go back to the master.
struct NoSink final : BatchSink {
  void finished(const BatchJob&, CaseOutcome&&) override {}
};

BatchSummary batch_master(const MpiSession& mpi, const std::vector<BatchJob>& jobs, BatchSink& sink,
                          const BatchOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  clear_stop_request();
  int64_t code = kOk;
  std::string msg;
  BatchSummary sum;
  sum.total = static_cast<int64_t>(jobs.size());
  std::vector<size_t> todo;
  try {
    todo = plan_batch(jobs, sink);
  } catch (const InputError& e) {
    code = kInputError;
    msg = e.what();
  } catch (const std::exception& e) {
    code = kOtherError;
    msg = e.what();
  }
  int64_t n_jobs = sum.total;
  MPI_Bcast(&n_jobs, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  bcast_status(code, msg);
  if (code != kOk) throw_status(code, msg);
  sum.skipped = sum.total - static_cast<int64_t>(todo.size());

  ProgressOptions po = opt.progress;
  if (opt.quiet) po.mode = ProgressMode::quiet;
  Progress progress(opt.name, sum.total, sum.skipped, static_cast<int64_t>(todo.size()), po);
  std::exception_ptr fatal;
  {
    StopSignals signals(opt.handle_signals);
    size_t next = 0;
    int64_t outstanding = 0;
    int active = mpi.size() - 1;
    std::vector<char> buf;
    int idle_us = 50;
    while (active > 0 || outstanding > 0) {
      // Poll with a short back-off instead of a blocking probe: Open MPI spins in blocking
      // calls, which would take a core away from the workers.
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) {
        std::this_thread::sleep_for(std::chrono::microseconds(idle_us));
        idle_us = std::min(idle_us * 2, 2000);
        continue;
      }
      idle_us = 50;
      if (st.MPI_TAG == kTagRequest) {
        int32_t slots = 0;
        MPI_Recv(&slots, 1, MPI_INT32_T, st.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        int64_t index = -1;
        if (next < todo.size() && stop_requested() == 0 && !fatal) {
          index = static_cast<int64_t>(todo[next]);
          try {
            sink.started(jobs[todo[next]]);
          } catch (...) {
            fatal = std::current_exception();
          }
          ++next;
          ++outstanding;
        } else {
          --active;
        }
        MPI_Send(&index, 1, MPI_INT64_T, st.MPI_SOURCE, kTagWork, MPI_COMM_WORLD);
      } else if (st.MPI_TAG == kTagResult) {
        int count = 0;
        MPI_Get_count(&st, MPI_BYTE, &count);
        buf.resize(static_cast<size_t>(count));
        MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, kTagResult, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        --outstanding;
        int64_t index = 0;
        std::memcpy(&index, buf.data(), sizeof index);
        std::vector<uint8_t> cbor(buf.begin() + sizeof index, buf.end());
        CaseOutcome o = decode_outcome(cbor);
        const bool ok = o.status == "done";
        if (!fatal) {
          try {
            sink.finished(jobs.at(static_cast<size_t>(index)), std::move(o));
          } catch (...) {
            fatal = std::current_exception();
          }
        }
        (ok ? sum.done : sum.failed) += 1;
        progress.case_finished(ok);
      } else {
        throw std::logic_error("mpi master: unexpected tag " + std::to_string(st.MPI_TAG));
      }
    }
    try {
      sink.close();
    } catch (...) {
      if (!fatal) fatal = std::current_exception();
    }
    sum.signal = stop_requested();
  }
  sum.interrupted = sum.signal != 0 || fatal != nullptr;
  progress.stop(sum.interrupted);
  try {
    if (fatal) std::rethrow_exception(fatal);
  } catch (const std::exception& e) {
    code = kOtherError;
    msg = e.what();
  }
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bcast_status(code, msg);
  bcast_batch_summary(sum);
  if (code != kOk) throw_status(code, msg);
  return sum;
}

BatchSummary batch_worker(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                          const BatchOptions& opt) {
  int64_t n_jobs = 0;
  MPI_Bcast(&n_jobs, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
  int64_t code = kOk;
  std::string msg;
  bcast_status(code, msg);
  if (code != kOk) throw_status(code, msg);
  if (n_jobs != static_cast<int64_t>(jobs.size()))
    std::abort();  // a bug: every rank builds the same jobs

  const int slots = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  // Signals are the master's to act on; here they must not kill the process mid-send.
  StopSignals signals(opt.handle_signals);
  // The main thread only talks MPI, so every evaluating thread is a TBB worker: reserve no
  // arena slot for the caller, and allow `slots` workers beyond the main thread.
  tbb::global_control workers(tbb::global_control::max_allowed_parallelism,
                              static_cast<size_t>(slots) + 1);
  tbb::task_arena arena(slots, 0);
  std::mutex mu;
  std::condition_variable cv;
  std::deque<std::pair<int64_t, CaseOutcome>> finished;
  int in_flight = 0;
  bool stopped = false;
  std::vector<char> buf;
  while (true) {
    while (!stopped && in_flight < slots) {
      int32_t free_slots = slots - in_flight;
      MPI_Send(&free_slots, 1, MPI_INT32_T, 0, kTagRequest, MPI_COMM_WORLD);
      int64_t index = -1;
      MPI_Recv(&index, 1, MPI_INT64_T, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (index < 0) {
        stopped = true;
        break;
      }
      ++in_flight;
      arena.enqueue([&, index] {
        CaseOutcome o = evaluate_isolated(evaluate, jobs.at(static_cast<size_t>(index)).point);
        std::lock_guard lk(mu);
        finished.emplace_back(index, std::move(o));
        cv.notify_one();
      });
    }
    if (stopped && in_flight == 0) break;
    std::deque<std::pair<int64_t, CaseOutcome>> ready;
    {
      std::unique_lock lk(mu);
      cv.wait(lk, [&] { return !finished.empty(); });
      ready.swap(finished);
    }
    for (auto& [index, o] : ready) {
      const std::vector<uint8_t> cbor = encode_outcome(o);
      buf.resize(sizeof index + cbor.size());
      std::memcpy(buf.data(), &index, sizeof index);
      std::memcpy(buf.data() + sizeof index, cbor.data(), cbor.size());
      MPI_Send(buf.data(), static_cast<int>(buf.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD);
      --in_flight;
    }
  }
  // Every enqueued job has reported back (in_flight == 0), so nothing still runs here.
  BatchSummary sum;
  bcast_status(code, msg);
  bcast_batch_summary(sum);
  if (code != kOk) throw_status(code, msg);
  return sum;
}

BatchSummary batch_on_ranks(const MpiSession& mpi, const std::vector<BatchJob>& jobs,
                            const Evaluator& evaluate, BatchSink& sink, const BatchOptions& opt) {
  return mpi.rank() == 0 ? batch_master(mpi, jobs, sink, opt) : batch_worker(jobs, evaluate, opt);
}

SweepSummary sweep_on_ranks(const MpiSession& mpi, const Study& study, const Evaluator& evaluate,
                            const SweepOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [](auto t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  const bool master = mpi.rank() == 0;
  int64_t code = kOk;
  std::string msg;
  std::optional<results::Store> store;
  results::RunPlan plan;
  std::vector<results::CaseSpec> specs;
  if (master) {
    try {
      specs = case_specs(study, opt.model_version);
      results::StoreOptions so;
      so.busy_timeout_ms = opt.busy_timeout_ms;
      store.emplace(opt.db_path, so);
      plan = store->begin_run(study_spec(study, opt.model_version), specs,
                              run_spec(opt, opt.threads, mpi.size()));
    } catch (const InputError& e) {
      code = kInputError;
      msg = e.what();
    } catch (const std::exception& e) {
      code = kOtherError;
      msg = e.what();
    }
  }
  bcast_status(code, msg);
  if (code != kOk) throw_status(code, msg);
  double db_s = since(t0);
  // Workers need the points only (the master keys and stores them).
  const std::vector<BatchJob> jobs = study_jobs(study, specs);
  const BatchOptions bo = batch_options(study, opt, opt.threads);

  SweepSummary sum;
  if (!master) {
    NoSink none;
    batch_on_ranks(mpi, jobs, evaluate, none, bo);
    bcast_status(code, msg);
    bcast_summary(sum);
    if (code != kOk) throw_status(code, msg);
    return sum;
  }
  StoreSinkOptions sso;
  sso.keep_profiles = study.record_profiles;
  sso.writer = opt.writer;
  StoreSink sink(*store, plan, sso);
  const BatchSummary bs = batch_on_ranks(mpi, jobs, evaluate, sink, bo);
  const results::WriterStats ws = sink.stats();
  sum.total = plan.total;
  sum.skipped = bs.skipped;
  sum.reused = plan.reused;
  sum.added = plan.added;
  sum.done = bs.done;
  sum.failed = bs.failed;
  sum.interrupted = bs.interrupted;
  sum.signal = bs.signal;
  try {
    const auto t1 = std::chrono::steady_clock::now();
    store->finish_run(plan.run_id, sum.interrupted, sum.done, sum.failed);
    db_s += since(t1);
    const auto counts = store->study(study.name).status_counts;
    sum.failed_in_study = counts.at("failed") + counts.at("invalid");
    sum.pending_in_study = counts.at("pending") + counts.at("running");
  } catch (const std::exception& e) {
    code = kOtherError;
    msg = e.what();
  }
  sum.db_busy_s = db_s + ws.busy_s;
  sum.transactions = ws.transactions;
  sum.wall_s = since(t0);
  bcast_status(code, msg);
  bcast_summary(sum);
  if (code != kOk) throw_status(code, msg);
  return sum;
}

}  // namespace

// Calls the session functions through the MPI profiling names (PMPI_*): Ipopt's sequential
// MUMPS (libdmumps_seq) exports dummy MPI_Init/MPI_Comm_rank/MPI_Finalize/MPI_Wtime that can
// win symbol resolution over libmpi's, and then every rank believes it is rank 0. libmpi
// always provides PMPI_*, the dummies never do.
MpiSession::MpiSession() {
  int init = 0;
  PMPI_Initialized(&init);
  if (!init) {
    int provided = 0;
    // Only the main thread talks MPI; TBB threads evaluate.
    PMPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    owner_ = true;
  }
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  PMPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  int fin = 0;
  PMPI_Finalized(&fin);
  if (owner_ && !fin) PMPI_Finalize();
}

BatchSummary run_batch_mpi(const std::vector<BatchJob>& jobs, const Evaluator& evaluate,
                           BatchSink& sink, const BatchOptions& options) {
  check_batch(jobs, evaluate, options);
  MpiSession mpi;
  if (mpi.size() == 1) return run_batch(jobs, evaluate, sink, options);
  return batch_on_ranks(mpi, jobs, evaluate, sink, options);
}

SweepSummary run_sweep_mpi(const Study& study, const Evaluator& evaluate,
                           const SweepOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("SweepOptions", why);
  if (!evaluate) throw InputError("SweepOptions", "no evaluator");
  if (study.points.empty()) throw InputError(study.source_path, "the design has no points");
  MpiSession mpi;
  if (mpi.size() == 1) return run_sweep(study, evaluate, options);
  return sweep_on_ranks(mpi, study, evaluate, options);
}

}  // namespace vdvp::studies
