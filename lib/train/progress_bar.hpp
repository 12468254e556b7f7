// A one-line progress bar with an ETA, redrawn in place with '\r'. Only on a terminal: when the
// stream is not a TTY (a log file, a test's pipe) nothing is drawn, so logs stay clean.
#pragma once
#include <chrono>
#include <cstdio>
#include <string>

namespace cwm::train {

// Whether stderr is a terminal.
bool stderr_is_terminal();

// "12m05s", "42s", "1h03m".
std::string format_duration(double seconds);

class ProgressBar {
 public:
  // `enabled` false: every call is a no-op.
  ProgressBar(bool enabled, std::FILE* out = stderr) : enabled_(enabled), out_(out) {}
  // Starts a pass of `total` units with a label ("epoch 3/50").
  void start(std::string label, long total);
  // `done` units finished so far; `note` is appended (the running loss).
  void update(long done, const std::string& note = "");
  // Erases the bar (the next update() draws it again; the ETA keeps counting from start()).
  void finish();

 private:
  bool enabled_;
  std::FILE* out_;
  std::string label_;
  long total_ = 0;
  std::chrono::steady_clock::time_point t0_;
  bool drawn_ = false;
};

}  // namespace cwm::train
