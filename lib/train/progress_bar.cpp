#include "train/progress_bar.hpp"

#include <unistd.h>

#include <cmath>

namespace cwm::train {

bool stderr_is_terminal() { return isatty(STDERR_FILENO) == 1; }

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%lds", s);
  return buf;
}

void ProgressBar::start(std::string label, long total) {
  label_ = std::move(label);
  total_ = total;
  t0_ = std::chrono::steady_clock::now();
  update(0);
}

void ProgressBar::update(long done, const std::string& note) {
  if (!enabled_ || total_ <= 0) return;
  constexpr int kWidth = 30;
  const double f = double(done) / double(total_);
  const int filled = int(f * kWidth);
  std::string bar(size_t(filled), '#');
  bar.resize(kWidth, '.');
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  const std::string eta = done > 0 ? format_duration(elapsed * double(total_ - done) / double(done)) : "?";
  std::fprintf(out_, "\r%s [%s] %3d%% %ld/%ld ETA %s %s\033[K", label_.c_str(), bar.c_str(), int(100 * f), done, total_,
               eta.c_str(), note.c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressBar::finish() {
  if (!enabled_ || !drawn_) return;
  std::fprintf(out_, "\r\033[K");
  std::fflush(out_);
  drawn_ = false;
}

}  // namespace cwm::train
