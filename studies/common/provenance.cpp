#include "common/provenance.hpp"

#include <array>
#include <cstdio>
#include <memory>

#ifndef CWM_SOURCE_DIR
#error "CWM_SOURCE_DIR must be defined by the build (studies/CMakeLists.txt)"
#endif
#ifndef CWM_VERSION
#error "CWM_VERSION must be defined by the build (the CMake project version)"
#endif

namespace cwm::study {
namespace {

// Single-quotes `s` for /bin/sh.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct CommandResult {
  bool ok = false;
  std::string output;
};

// Runs `command` through popen and returns its stdout; ok is false when it exits non-zero.
CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  r.ok = pclose(pipe) == 0;
  return r;
}

}  // namespace

std::filesystem::path source_dir() { return std::filesystem::path(CWM_SOURCE_DIR); }

std::string git_revision(const std::filesystem::path& dir) {
  const std::string git = "git -C " + shell_quote(dir.string());
  auto trimmed = [](CommandResult r) {
    while (!r.output.empty() && (r.output.back() == '\n' || r.output.back() == '\r')) r.output.pop_back();
    return r;
  };
  CommandResult head = trimmed(run(git + " rev-parse HEAD 2>/dev/null"));
  if (!head.ok || head.output.empty()) return "unknown";
  const CommandResult code =
      trimmed(run(git + " log -1 --format=%H -- . ':(exclude)results' ':(exclude)paper' 2>/dev/null"));
  if (code.ok && code.output.size() == head.output.size()) head.output = code.output;
  const CommandResult status =
      run(git + " status --porcelain -- . ':(exclude)results' ':(exclude)paper' 2>/dev/null");
  if (!status.ok) return "unknown";
  return status.output.empty() ? head.output : head.output + "-dirty";
}

std::string toolkit_version() { return CWM_VERSION; }

}  // namespace cwm::study
