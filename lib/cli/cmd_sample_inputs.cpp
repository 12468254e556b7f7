// cwm sample-inputs: a reproducible rollout input file (input.z0, input.actions, input.rw0) for a
// configuration: points uniform in direction with radius uniform in [0, r_max), standard normal
// actions, router weights softmax(2 xi). Every draw is Philox-seeded. With --noise-seed S it also
// writes the thermostat draws input.noise [H, N, B, D] of PhiloxNoise(S) in the order a rollout
// consumes them, so that `cwm rollout` on the file equals `cwm rollout --seed S` on the same file
// without them, and another implementation can be handed the same draws (`cwm check`).
#include <optional>

#include "cli/commands.hpp"
#include "random/noise.hpp"
#include "model/model_io.hpp"
#include "model/sample_inputs.hpp"

namespace cwm::cli {
namespace {

std::function<int()> add_sample_inputs(CLI::App& app) {
  struct Opts {
    std::string config, weights, out;
    int64_t B = 16, H = 8;
    double r_max = 0.6;
    uint64_t seed = 0;
    std::optional<uint64_t> noise_seed;
  };
  auto o = std::make_shared<Opts>();
  auto* s = app.add_subcommand("sample-inputs", "Write a reproducible rollout input file");
  s->add_option("--config", o->config, "model configuration JSON file");
  s->add_option("--weights", o->weights, "take the configuration from this weights file instead");
  s->add_option("--batch", o->B, "batch size B")->check(CLI::PositiveNumber);
  s->add_option("--horizon", o->H, "horizon H")->check(CLI::PositiveNumber);
  s->add_option("--radius", o->r_max, "largest start radius (< 1)")->check(CLI::Range(0.0, 0.999999));
  s->add_option("--seed", o->seed, "seed");
  s->add_option("--noise-seed", o->noise_seed, "also write input.noise [H,N,B,D]: the draws of cwm rollout --seed S");
  s->add_option("--out", o->out, "output file")->required();
  return [o] {
    ModelConfig c;
    if (!o->config.empty()) c = parse_config_text(read_text_file(o->config), o->config);
    else c = config_from_metadata(io::read(o->weights.empty() ? default_weights_path() : o->weights), "weights");
    const Index B = o->B, H = o->H, D = c.latent_dim, A = c.action_width(), K = c.num_charts;
    const RolloutInputs in = sample_rollout_inputs(c, B, H, o->r_max, o->seed);
    io::File f;
    f.tensors["input.z0"] = io::from_matrix(in.z0, {B, D});
    f.tensors["input.actions"] = io::from_matrix(in.actions, {B, H, A});
    f.tensors["input.rw0"] = io::from_matrix(in.rw0, {B, K});
    f.metadata["config"] = to_json_text(c);
    f.metadata["seed"] = std::to_string(o->seed);
    if (o->noise_seed) {
      const Index N = c.n_refine_steps;
      PhiloxNoise<double> noise(*o->noise_seed);
      std::vector<double> draws;
      draws.reserve(static_cast<size_t>(H * N * B * D));
      Mat<double> xi(B, D);
      for (Index k = 0; k < H * N; ++k) {  // one [B, D] block per O sub-step, in rollout order
        noise.normal(xi);
        draws.insert(draws.end(), xi.data(), xi.data() + xi.size());
      }
      f.tensors["input.noise"] = io::Tensor::from_doubles(io::DType::F64, {H, N, B, D}, draws);
      f.metadata["noise_seed"] = std::to_string(*o->noise_seed);
    }
    io::write_atomic(o->out, f);
    return 0;
  };
}

const bool registered = register_command(130, add_sample_inputs);
}  // namespace
}  // namespace cwm::cli
