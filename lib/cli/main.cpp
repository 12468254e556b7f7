// cwm: the command-line oracle. Each subcommand lives in its own file (cli/cmd_*.cpp) and
// registers itself here; every failure is one line on stderr and exit code 1 (2 for usage).
// Built twice: `cwm-full` with every subcommand, `cwm` without those needing Ceres or SUNDIALS,
// which hands any other command line to `cwm-full` (cli/dispatch.hpp).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/dispatch.hpp"
#include "core/allocator.hpp"
#include "core/types.hpp"
#include "model/config.hpp"

int main(int argc, char** argv) {
  cwm::tune_allocator_for_batches();
  cwm::back_heap_with_huge_pages(std::size_t(32) << 20);
  CLI::App app{"cwm: the covariant geometric world model toolkit"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Expand all help");
  // The toolkit's version and the PyTorch commits its reference-exact mode reproduces.
  app.set_version_flag("--version", std::string("cwm ") + CWM_VERSION + "\nreference versions: FragileTech/fragile@" +
                                        cwm::reference_version_name(cwm::ReferenceVersion::V1) + " (v1), @" +
                                        cwm::reference_version_name(cwm::ReferenceVersion::V2) +
                                        " (v2); --reference-version selects one");
  auto& commands = cwm::cli::registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  for (auto& c : commands) c.attach(app);
#ifdef CWM_FULL_EXECUTABLE
  if (!cwm::cli::runs_here(app, argc, argv)) return cwm::cli::exec_full(CWM_FULL_EXECUTABLE, argv);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "cwm: " << e.what() << "\n";
    return 2;
  }
  try {
    for (auto& c : commands)
      if (c.parsed()) return c.run();
  } catch (const cwm::InputError& e) {
    std::cerr << "cwm: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "cwm: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
