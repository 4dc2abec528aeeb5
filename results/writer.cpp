#include "results/writer.hpp"

#include <time.h>

#include <stdexcept>

#include "common/error.hpp"

namespace vdvp::results {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

bool WriterOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* msg) {
    if (error) *error = msg;
    return false;
  };
  if (batch_size < 1) return fail("batch_size must be >= 1");
  if (max_delay_ms < 0) return fail("max_delay_ms must be >= 0");
  if (max_queued < batch_size) return fail("max_queued must be >= batch_size");
  if (heartbeat_ms < 1) return fail("heartbeat_ms must be >= 1");
  return true;
}

Writer::Writer(Store& store, int64_t run_id, const WriterOptions& options)
    : store_(store), run_id_(run_id), options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("WriterOptions", why);
  thread_ = std::thread([this] { loop(); });
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Writer::check_error_locked() const {
  if (error_) std::rethrow_exception(error_);
}

void Writer::started(int64_t case_id) {
  std::lock_guard lk(mu_);
  check_error_locked();
  if (closed_) throw std::logic_error("Writer::started after close");
  started_.push_back(case_id);
  wake_.notify_one();
}

void Writer::submit(CaseResult result) {
  std::unique_lock lk(mu_);
  drained_.wait(lk, [&] {
    return error_ || closing_ || static_cast<int>(results_.size()) < options_.max_queued;
  });
  check_error_locked();
  if (closed_) throw std::logic_error("Writer::submit after close");
  results_.push_back(std::move(result));
  wake_.notify_one();
}

void Writer::loop() {
  using clock = std::chrono::steady_clock;
  std::unique_lock lk(mu_);
  for (;;) {
    const bool work = wake_.wait_for(lk, std::chrono::milliseconds(options_.heartbeat_ms), [&] {
      return closing_ || !results_.empty() || !started_.empty();
    });
    if (!work) {
      // Nothing to write for a while (long cases): renew the lease on its own. A failed
      // renewal is not fatal (a lock held by a reader, say); the next batch tries again.
      lk.unlock();
      bool ok = true;
      try {
        store_.heartbeat(run_id_);
      } catch (...) {
        ok = false;
      }
      lk.lock();
      if (ok) ++stats_.heartbeats;
      continue;
    }
    if (results_.empty() && started_.empty() && closing_) break;
    // Collect for up to max_delay or until a batch is full, then write without the lock.
    const auto deadline = clock::now() + std::chrono::milliseconds(options_.max_delay_ms);
    wake_.wait_until(lk, deadline, [&] {
      return closing_ || static_cast<int>(results_.size()) >= options_.batch_size;
    });
    std::vector<int64_t> started;
    started.swap(started_);
    std::vector<CaseResult> batch;
    if (static_cast<int>(results_.size()) <= options_.batch_size) {
      batch.swap(results_);
    } else {
      batch.assign(std::make_move_iterator(results_.begin()),
                   std::make_move_iterator(results_.begin() + options_.batch_size));
      results_.erase(results_.begin(), results_.begin() + options_.batch_size);
    }
    drained_.notify_all();
    lk.unlock();
    const auto t0 = clock::now();
    const double c0 = thread_cpu_s();
    std::exception_ptr err;
    try {
      store_.write_batch(run_id_, started, batch);
    } catch (...) {
      err = std::current_exception();
    }
    const double dt = std::chrono::duration<double>(clock::now() - t0).count();
    const double dc = thread_cpu_s() - c0;
    lk.lock();
    if (err) {
      error_ = err;
      results_.clear();
      started_.clear();
      drained_.notify_all();
      break;
    }
    ++stats_.transactions;
    stats_.results += static_cast<int64_t>(batch.size());
    stats_.started += static_cast<int64_t>(started.size());
    stats_.busy_s += dt;
    stats_.cpu_s += dc;
  }
}

void Writer::close() {
  {
    std::lock_guard lk(mu_);
    if (closed_) {
      check_error_locked();
      return;
    }
    closing_ = true;
    closed_ = true;
    wake_.notify_all();
    drained_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard lk(mu_);
  check_error_locked();
}

std::exception_ptr Writer::error() const {
  std::lock_guard lk(mu_);
  return error_;
}

WriterStats Writer::stats() const {
  std::lock_guard lk(mu_);
  return stats_;
}

}  // namespace vdvp::results
