// What the training tests share: a small model configuration, teacher data for it, and the
// comparisons of two runs (log lines, the per-epoch log without its wall-clock column, the
// serialised weights).
#pragma once
#include <fstream>
#include <string>
#include <vector>

#include "data/teacher.hpp"
#include "integrators/fields/field_spec.hpp"
#include "io/safetensors.hpp"
#include "model/model_io.hpp"

namespace cwm::test {

inline ModelConfig small_config() {
  ModelConfig c;  // the default integrator constants (T_c = 0.1, dt = 0.01, N = 3) at small sizes
  c.latent_dim = 4, c.action_dim = 2, c.num_charts = 3, c.d_model = 8;
  return c;
}

// small_config() with jumps on, as the CLI tests' config.json.
inline const char* kSmallConfigJson =
    R"({"latent_dim": 4, "action_dim": 2, "num_charts": 3, "d_model": 8, "dt": 0.01, "gamma_friction": 1.0,
        "T_c": 0.1, "alpha_potential": 0.5, "beta_curl": 0.1, "gamma_risk": 0.01, "use_boris": true,
        "use_jump": true, "n_refine_steps": 3, "jump_beta": 1.0, "min_length": 0.03})";

// S sequences of T frames of the default model's teacher (seed 1) for small_config().
inline data::LatentDataset teacher_data(Index S, Index T, double jump_probability) {
  const ModelConfig c = small_config();
  const auto f = fields::make_field<double>("hyperbolic-drive:alpha=0.5+harmonic:omega=2+multiplane-curl:s=2", c.latent_dim);
  data::TeacherOptions o;
  o.sequences = S, o.length = T, o.seed = 1, o.jump_probability = jump_probability;
  return data::generate_teacher_data(*f, c, data::step_params_of(c), o);
}

inline std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

// A per-epoch log row without its `seconds` column (the only one that may differ between runs).
inline std::string without_seconds(const std::string& row) {
  const size_t a = row.find(','), b = row.find(',', a + 1);
  return row.substr(0, a) + row.substr(b);
}

inline std::vector<std::byte> weights_bytes(WorldModelParams<double> w, const ModelConfig& c) {
  return io::serialize(state_dict(w, c));
}

}  // namespace cwm::test
