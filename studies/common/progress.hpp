// A progress bar with an ETA on stderr, drawn only when stderr is a terminal: redirected runs
// (CI, `> log 2>&1`) stay silent so their logs hold only what matters. Thread safe: workers
// may call advance() concurrently.
#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace cwm::study {

class Progress {
 public:
  // `total` units of work; `enabled` defaults to isatty(2).
  Progress(std::string label, std::size_t total);
  Progress(std::string label, std::size_t total, bool enabled);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  // Finishes the line (if anything was drawn).
  ~Progress();

  void advance(std::size_t units = 1);
  std::size_t done() const { return done_.load(); }
  bool enabled() const { return enabled_; }

  // "12s", "3m05s", "1h02m": the ETA's format, exposed for tests.
  static std::string format_duration(double seconds);

 private:
  void draw(std::size_t done, bool final);

  std::string label_;
  std::size_t total_;
  bool enabled_;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex draw_mutex_;
  bool drawn_ = false;
};

}  // namespace cwm::study
