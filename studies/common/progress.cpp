#include "common/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "distributed/communicator.hpp"

namespace cwm::study {
namespace {
constexpr int kBarWidth = 30;
constexpr auto kRedrawInterval = std::chrono::milliseconds(100);  // keeps terminal I/O negligible
}  // namespace

Progress::Progress(std::string label, std::size_t total)
    : Progress(std::move(label), total, ::isatty(2) == 1 && dist::is_root()) {}  // one bar per run, rank 0's

Progress::Progress(std::string label, std::size_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled),
      start_(std::chrono::steady_clock::now()), last_draw_(start_ - kRedrawInterval) {}

Progress::~Progress() {
  if (!enabled_) return;
  std::lock_guard lock(draw_mutex_);
  if (drawn_) {
    draw(done_.load(), true);
    std::fputc('\n', stderr);
    std::fflush(stderr);
  }
}

void Progress::advance(std::size_t units) {
  const std::size_t done = done_.fetch_add(units) + units;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is drawing; skipping one frame is fine
  if (now - last_draw_ < kRedrawInterval && done < total_) return;
  last_draw_ = now;
  draw(done, false);
}

void Progress::draw(std::size_t done, bool final) {
  const double frac = total_ ? std::min(1.0, static_cast<double>(done) / static_cast<double>(total_)) : 1.0;
  const int filled = static_cast<int>(std::lround(frac * kBarWidth));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string tail;
  if (final || done >= total_)
    tail = "in " + format_duration(elapsed);
  else if (done > 0)
    tail = "ETA " + format_duration(elapsed * static_cast<double>(total_ - done) / static_cast<double>(done));
  else
    tail = "ETA --";
  std::fprintf(stderr, "\r%s [%s%s] %3d%% %zu/%zu %s\033[K", label_.c_str(),
               std::string(static_cast<size_t>(filled), '#').c_str(),
               std::string(static_cast<size_t>(kBarWidth - filled), '.').c_str(),
               static_cast<int>(std::floor(frac * 100)), done, total_, tail.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

std::string Progress::format_duration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "--";
  const long s = std::lround(seconds);
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%lds", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  return buf;
}

}  // namespace cwm::study
