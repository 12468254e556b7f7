// cwm init: a freshly initialised model (the reference's initial distributions, Philox-seeded).
#include <iostream>

#include "cli/commands.hpp"
#include "model/model_io.hpp"

namespace cwm::cli {

namespace {
std::function<int()> add_init(CLI::App& app) {
  struct Opts {
    std::string config, out;
    uint64_t seed = 0;
    bool f32 = false;
  };
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("init", "Write a freshly initialised model");
  s->add_option("--config", o->config, "model configuration JSON file")->required();
  s->add_option("--seed", o->seed, "seed of the initialisation")->required();
  s->add_option("--out", o->out, "output weights file")->required();
  s->add_flag("--f32", o->f32, "store the weights as F32");
  return [o] {
    const ModelConfig c = parse_config_text(read_text_file(o->config), o->config);
    WorldModelParams<double> w = init_params(c, o->seed);
    io::File f = state_dict(w, c, o->f32);
    f.metadata["init_seed"] = std::to_string(o->seed);
    io::write_atomic(o->out, f);
    return 0;
  };
}

const bool registered = register_command(110, add_init);
}  // namespace

}  // namespace cwm::cli
