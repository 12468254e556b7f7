// The subcommand registry of the `cwm` executable. A command is a function that adds its
// subcommand (options bound to its own state) and returns the action to run when it was chosen.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "io/text_file.hpp"

namespace cwm::cli {

struct Command {
  std::function<std::function<int()>(CLI::App&)> add;  // registers the subcommand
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

// One registration function per cli/cmd_*.cpp.
std::function<int()> add_rollout(CLI::App& app);
std::function<int()> add_init(CLI::App& app);
std::function<int()> add_info(CLI::App& app);

inline std::vector<Command> all_commands() {
  return {{add_rollout}, {add_init}, {add_info}};
}

// The shipped default model and demo input (results/model/).
std::string default_weights_path();
std::string demo_inputs_path();

}  // namespace cwm::cli
