#include "cli/dispatch.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>

namespace cwm::cli {

bool runs_here(const CLI::App& app, int argc, char** argv) {
  if (argc < 2) return false;
  const std::string first = argv[1];
  if (first == "--version") return true;
  for (const CLI::App* sub : app.get_subcommands({}))
    if (sub->check_name(first)) return true;
  return false;
}

int exec_full(const char* full_name, char** argv) {
  // The executable's own directory, not argv[0]'s: `cwm` may have been found on PATH.
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path full = (ec ? std::filesystem::path(argv[0]).parent_path() : self.parent_path()) / full_name;
  execv(full.c_str(), argv);
  std::cerr << "cwm: cannot run " << full.string() << ": " << std::strerror(errno) << "\n";
  return 1;
}

}  // namespace cwm::cli
