// Rollout inputs and outputs as safetensors: validation of `input.*` against a configuration and
// the reference's output names.
#pragma once
#include <optional>

#include "io/safetensors.hpp"
#include "model/config.hpp"
#include "model/rollout.hpp"

namespace cwm {

struct RolloutInputs {
  Mat<double> z0;       // [B, D]
  Mat<double> actions;  // [B, H*A]
  Mat<double> rw0;      // [B, K]
  std::optional<std::vector<double>> noise;  // [H, N, B, D] flattened, if the file has input.noise
  Index B = 0, H = 0;
};

// Reads and validates input.z0 [B, D], input.actions [B, H, A], input.rw0 [B, K] and the optional
// input.noise [H, N, B, D]: float dtypes, shapes consistent with the config and each other, H >= 1,
// finite values, |z0| < 1, router weights >= 0 summing to 1 within 1e-6. InputError otherwise.
RolloutInputs read_rollout_inputs(const io::File& f, const ModelConfig& c, const std::string& what);

// The outputs under the reference's names (z_trajectory, momenta, chart_logits, jumped, phi_eff,
// router_weights_final, energy_var, hodge_*), prefixed by `prefix` (e.g. "" or "output.").
io::File rollout_outputs(const RolloutOutput<double>& o, const ModelConfig& c, const std::string& prefix = "");

}  // namespace cwm
