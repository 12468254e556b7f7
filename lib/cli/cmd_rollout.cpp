// cwm rollout: the world model's forward pass on a file of inputs (a golden *.io.safetensors is one).
#include <iostream>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "model/model_io.hpp"
#include "model/rollout_finite.hpp"
#include "model/rollout_io.hpp"

namespace cwm::cli {

namespace {
std::function<int()> add_rollout(CLI::App& app) {
  struct Opts {
    std::string weights, inputs, out, reference_version, config;
    uint64_t seed = 0;
    bool summary = false;
  };
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("rollout", "Roll the world model out on input.z0 / input.actions / input.rw0");
  s->add_option("--weights", o->weights, "weights (safetensors state dict); default: the shipped model");
  s->add_option("--inputs", o->inputs, "inputs (input.z0 [B,D], input.actions [B,H,A], input.rw0 [B,K], optional input.noise [H,N,B,D])")
      ->required();
  s->add_option("--out", o->out, "output safetensors file")->required();
  s->add_option("--config", o->config, "model configuration JSON file (default: the weights' __metadata__.config)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--seed", o->seed, "seed of the Philox thermostat noise when the inputs carry no input.noise");
  s->add_flag("--summary", o->summary, "print a one-paragraph summary of the rollout");
  return [o] {
    const CliModel cm = load_cli_model(o->weights, o->config, o->reference_version);
    const std::string& weights = cm.weights;
    const WorldModel<double>& m = cm.model;
    const io::File in_file = io::read(o->inputs);
    const RolloutInputs in = read_rollout_inputs(in_file, m.config(), o->inputs);
    std::unique_ptr<NoiseSource<double>> noise;
    if (in.noise) noise = std::make_unique<TensorNoise<double>>(*in.noise, in.B, m.config().latent_dim);
    else noise = std::make_unique<PhiloxNoise<double>>(o->seed);
    const auto out = rollout(m, in.z0, in.actions, in.rw0, *noise);
    require_finite_rollout(out);
    io::File f = rollout_outputs(out, m.config());
    f.metadata["weights"] = weights;
    f.metadata["reference_version"] = reference_version_name(m.config().version);
    f.metadata["noise"] = in.noise ? "input.noise" : "philox seed " + std::to_string(o->seed);
    io::write_atomic(o->out, f);
    if (o->summary) {
      int jumps = 0;
      for (auto j : out.jumped) jumps += j;
      const Index D = m.config().latent_dim;
      double rmax = 0;
      for (Index b = 0; b < out.B; ++b)
        for (Index t = 0; t < out.H; ++t) rmax = std::max(rmax, out.z_trajectory.block(b, t * D, 1, D).norm());
      std::cout << "rollout: B=" << out.B << " H=" << out.H << " N=" << m.config().n_refine_steps << " D=" << D
                << "  max |z| = " << rmax << "  jumps = " << jumps << "  energy_var = " << out.energy_var
                << "  mean phi_eff(H) = " << out.phi_eff.col(out.H - 1).mean()
                << "  mean harmonic ratio = " << out.hodge_harmonic_ratio.mean() << "\n  written to " << o->out << "\n";
    }
    return 0;
  };
}

const bool registered = register_command(100, add_rollout);
}  // namespace

}  // namespace cwm::cli
