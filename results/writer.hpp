#pragma once
// The one writer thread of a sweep. Workers hand it "started" marks and results; it commits
// them in batched transactions (every `batch_size` results or `max_delay_ms` after the first
// uncommitted one, whichever comes first), so the database costs little per case and a kill
// loses at most the uncommitted batch (those cases are simply redone on resume).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "results/store.hpp"

namespace vdvp::results {

struct WriterOptions {
  int batch_size = 256;    // results per transaction at most
  int max_delay_ms = 250;  // a result waits at most this long before it is committed
  int max_queued = 4096;   // submit() blocks above this many queued results (memory bound)
  // The run's lease (Store::heartbeat) is renewed with every batch and, while no result
  // arrives (long cases), at least this often. Well below RunSpec::lease_s.
  int heartbeat_ms = 5000;
  bool IsValid(std::string* error) const;
};

struct WriterStats {
  int64_t transactions = 0;
  int64_t results = 0;
  int64_t started = 0;
  int64_t heartbeats = 0;  // lease renewals without a batch
  double busy_s = 0;       // wall time spent inside write transactions
  double cpu_s = 0;        // CPU time of the writer thread in them (robust on a loaded machine)
};

class Writer {
 public:
  // The store must outlive the writer and must not be used by anyone else until close().
  Writer(Store& store, int64_t run_id, const WriterOptions& options = {});
  ~Writer();  // close()s, swallowing a write error (call close() to see it)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void started(int64_t case_id);
  void submit(CaseResult result);
  // Flushes everything queued, joins the thread and rethrows the first write error.
  void close();
  // Non-null once a write failed; later submits throw it.
  std::exception_ptr error() const;
  WriterStats stats() const;

 private:
  void loop();
  void check_error_locked() const;

  Store& store_;
  int64_t run_id_;
  WriterOptions options_;
  mutable std::mutex mu_;
  std::condition_variable wake_;     // to the writer: something queued or closing
  std::condition_variable drained_;  // to producers: the queue shrank
  std::vector<int64_t> started_;
  std::vector<CaseResult> results_;
  bool closing_ = false;
  bool closed_ = false;
  std::exception_ptr error_;
  WriterStats stats_;
  std::thread thread_;
};

}  // namespace vdvp::results
