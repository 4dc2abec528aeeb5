#include "studies/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "common/error.hpp"

namespace vdvp::studies {

bool ProgressOptions::IsValid(std::string* error) const {
  if (!(live_interval_s > 0) || !(plain_interval_s > 0)) {
    if (error) *error = "live_interval_s and plain_interval_s must be > 0";
    return false;
  }
  return true;
}

bool stderr_is_interactive() {
  const char* ci = std::getenv("CI");
  if (ci && *ci && std::string(ci) != "0" && std::string(ci) != "false") return false;
  return isatty(STDERR_FILENO) != 0;
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<int64_t>(std::llround(s));
  char buf[32];
  if (t < 60)
    std::snprintf(buf, sizeof buf, "%llds", static_cast<long long>(t));
  else if (t < 3600)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", static_cast<long long>(t / 60),
                  static_cast<long long>(t % 60));
  else
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", static_cast<long long>(t / 3600),
                  static_cast<long long>((t % 3600) / 60));
  return buf;
}

std::string progress_line(const ProgressSnapshot& s, int bar_width) {
  const int64_t finished = s.done + s.failed;
  const double frac =
      s.todo > 0 ? static_cast<double>(finished) / static_cast<double>(s.todo) : 1.0;
  std::string line;
  if (bar_width > 0) {
    const int filled = static_cast<int>(std::floor(frac * bar_width));
    line += '[';
    line += std::string(filled, '#');
    line += std::string(bar_width - filled, '-');
    line += "] ";
  }
  char buf[256];
  std::snprintf(buf, sizeof buf, "%lld/%lld | %lld done, %lld failed",
                static_cast<long long>(finished), static_cast<long long>(s.todo),
                static_cast<long long>(s.done), static_cast<long long>(s.failed));
  line += buf;
  if (s.skipped > 0) line += ", " + std::to_string(s.skipped) + " skipped";
  const double rate = s.elapsed_s > 0 ? static_cast<double>(finished) / s.elapsed_s : 0.0;
  const int decimals = rate >= 100 ? 0 : rate >= 10 ? 1 : 2;
  std::snprintf(buf, sizeof buf, " | %.*f cases/s", decimals, rate);
  line += buf;
  if (finished < s.todo) {
    line += " | ETA ";
    line += rate > 0 ? format_duration(static_cast<double>(s.todo - finished) / rate) : "?";
  } else {
    line += " | " + format_duration(s.elapsed_s);
  }
  return line;
}

Progress::Progress(std::string label, int64_t total, int64_t skipped, int64_t todo,
                   const ProgressOptions& options)
    : label_(std::move(label)),
      options_(options),
      out_(options.out ? *options.out : std::cerr),
      total_(total),
      skipped_(skipped),
      todo_(todo),
      start_(std::chrono::steady_clock::now()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("ProgressOptions", why);
  mode_ = options.mode;
  if (mode_ == ProgressMode::automatic)
    mode_ = stderr_is_interactive() ? ProgressMode::live : ProgressMode::plain;
  if (mode_ != ProgressMode::quiet) ticker_ = std::thread([this] { tick_loop(); });
}

Progress::~Progress() { stop(false); }

void Progress::case_finished(bool ok) { (ok ? done_ : failed_).fetch_add(1); }

ProgressSnapshot Progress::snapshot() const {
  ProgressSnapshot s;
  s.total = total_;
  s.skipped = skipped_;
  s.todo = todo_;
  s.done = done_.load();
  s.failed = failed_.load();
  s.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return s;
}

void Progress::print(bool final, bool interrupted) {
  const ProgressSnapshot s = snapshot();
  if (mode_ == ProgressMode::live) {
    out_ << '\r' << label_ << ' ' << progress_line(s, 30);
    if (interrupted) out_ << " | interrupted";
    out_ << "\x1b[K";  // clear what a longer previous line left
    if (final) out_ << '\n';
  } else {
    out_ << label_ << ' ' << progress_line(s, 0);
    if (interrupted) out_ << " | interrupted";
    out_ << '\n';
  }
  out_.flush();
}

void Progress::tick_loop() {
  const double dt =
      mode_ == ProgressMode::live ? options_.live_interval_s : options_.plain_interval_s;
  std::unique_lock lk(mu_);
  for (;;) {
    if (cv_.wait_for(lk, std::chrono::duration<double>(dt), [&] { return stopping_; })) return;
    print(false, false);
  }
}

void Progress::stop(bool interrupted) {
  {
    std::lock_guard lk(mu_);
    if (stopped_) return;
    stopped_ = true;
    stopping_ = true;
  }
  cv_.notify_all();
  if (ticker_.joinable()) ticker_.join();
  if (mode_ != ProgressMode::quiet) print(true, interrupted);
}

}  // namespace vdvp::studies
