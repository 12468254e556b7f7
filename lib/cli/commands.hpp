// The subcommand registry of the `cwm` executable. Each cli/cmd_*.cpp registers itself with
//   static const bool registered = cwm::cli::register_command(100, add_rollout);
// (the number orders `cwm --help`), so adding a command never edits a shared list. A registration
// function adds its subcommand (options bound to its own state) and returns the action to run.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "io/shipped_model.hpp"
#include "io/text_file.hpp"

namespace cwm::cli {

using AddCommand = std::function<std::function<int()>(CLI::App&)>;

struct Command {
  int order = 0;
  AddCommand add;
  CLI::App* sub = nullptr;
  std::function<int()> action;

  void attach(CLI::App& app) {
    const size_t before = app.get_subcommands({}).size();
    action = add(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) sub = subs.back();
  }
  bool parsed() const { return sub && sub->parsed(); }
  int run() const { return action(); }
};

inline std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
inline bool register_command(int order, AddCommand add) {
  registry().push_back({order, std::move(add), nullptr, {}});
  return true;
}

// The shipped default model and demo input (results/model/).
using io::default_weights_path;
using io::demo_inputs_path;

}  // namespace cwm::cli
