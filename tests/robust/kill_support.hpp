// What the kill tests share (issue 18 part 4): running a command and sending it SIGKILL at a
// seeded random moment, and checking that a directory holds only complete files plus temporaries
// that are recognisably temporary (io/atomic_file.hpp's "<file>.tmp.<pid>", a study's
// ".staging-<pid>/", both ignored by .gitignore and cleaned up by the next writer).
#pragma once
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include "random/noise.hpp"

namespace cwm::test {

// Draw k of the kill moments: uniform in [0, 1), from Philox(seed) (integrators/noise.hpp).
inline double kill_fraction(std::uint64_t seed, std::uint64_t k) {
  return 0.5 * std::erfc(-philox_normal(seed, k, 0, 0) / std::sqrt(2.0));
}

// Runs `shell_command` (through /bin/sh, exec'd so the pid is the command's) and sends it
// SIGKILL after `seconds` unless it has exited by then. True if it was killed.
inline bool run_and_kill_after(const std::string& shell_command, double seconds) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string cmd = "exec " + shell_command + " >/dev/null 2>&1 </dev/null";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  if (pid < 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status);
}

// Seconds a command takes to run to the end (the scale of the kill moments).
inline double seconds_to_run(const std::string& shell_command) {
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system((shell_command + " >/dev/null 2>&1 </dev/null").c_str());
  if (rc != 0) return -1;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A temporary a killed writer may leave: "<name>.tmp.<pid>" or a ".staging-<pid>" directory.
inline bool is_recognised_temporary(const std::filesystem::path& p) {
  static const std::regex tmp(R"(.+\.tmp\.[0-9]+|\.staging-[0-9]+)");
  return std::regex_match(p.filename().string(), tmp);
}

// The entries of `dir` that are neither in `expected` nor recognised temporaries.
inline std::set<std::string> unexpected_entries(const std::filesystem::path& dir, const std::set<std::string>& expected) {
  std::set<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!expected.count(name) && !is_recognised_temporary(e.path())) out.insert(name);
  }
  return out;
}

}  // namespace cwm::test
