// Git-style dispatch between the two executables of the command line (lib/CMakeLists.txt):
// `cwm` links no solver library and runs the subcommands it has; for any other command line it
// replaces itself with `cwm-full` (every subcommand, Ceres and SUNDIALS linked), so the user sees
// one program: the same help, messages and exit codes.
#pragma once
#include <CLI/CLI.hpp>

namespace cwm::cli {

// True when this executable has the subcommand argv[1] names, so it parses the command line
// itself, and for --version (the same text in both); false for a subcommand it lacks, for no
// subcommand and for any other top-level flag (--help lists every subcommand, so only the full
// executable can print it).
bool runs_here(const CLI::App& app, int argc, char** argv);

// Execs `full_name` from this executable's directory with argv unchanged. Returns only when the
// exec fails, with the exit code after a one-line message.
int exec_full(const char* full_name, char** argv);

}  // namespace cwm::cli
