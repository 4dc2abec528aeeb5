#pragma once
// Sweep progress on stderr. On a terminal: one live line redrawn a few times a second (bar,
// done/failed counts, rate, ETA). Not on a terminal (log files, CI): a plain line every few
// seconds. Quiet: nothing. A ticker thread prints, so slow cases still show a heartbeat and
// the workers never wait on the terminal.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace vdvp::studies {

enum class ProgressMode { automatic, live, plain, quiet };

struct ProgressOptions {
  ProgressMode mode = ProgressMode::automatic;  // automatic: live iff stderr_is_interactive()
  double live_interval_s = 0.2;
  double plain_interval_s = 5.0;
  std::ostream* out = nullptr;  // nullptr = std::cerr
  bool IsValid(std::string* error) const;
};

// isatty(2) and the CI environment variable unset (or "0"/"false").
bool stderr_is_interactive();

struct ProgressSnapshot {
  int64_t total = 0;    // cases in the study
  int64_t skipped = 0;  // done before this run
  int64_t todo = 0;     // to evaluate in this run
  int64_t done = 0;     // finished ok in this run
  int64_t failed = 0;   // failed in this run
  double elapsed_s = 0;
};

// One line without newline, e.g. "[#####-----] 50/100 | 48 done, 2 failed, 20 skipped |
// 12.5 cases/s | ETA 4s". `bar_width` 0 omits the bar (plain mode).
std::string progress_line(const ProgressSnapshot& s, int bar_width);
std::string format_duration(double seconds);  // "42s", "3m05s", "2h07m"

class Progress {
 public:
  Progress(std::string label, int64_t total, int64_t skipped, int64_t todo,
           const ProgressOptions& options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void case_finished(bool ok);  // thread-safe, lock-free
  void stop(bool interrupted);  // prints the final line once
  ProgressSnapshot snapshot() const;
  ProgressMode mode() const { return mode_; }

 private:
  void tick_loop();
  void print(bool final, bool interrupted);

  std::string label_;
  ProgressOptions options_;
  ProgressMode mode_;
  std::ostream& out_;
  int64_t total_, skipped_, todo_;
  std::atomic<int64_t> done_{0}, failed_{0};
  std::chrono::steady_clock::time_point start_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  bool stopped_ = false;
  std::thread ticker_;
};

}  // namespace vdvp::studies
