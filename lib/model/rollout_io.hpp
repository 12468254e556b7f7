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

// The matrix outputs under their names with their tensor shapes, put(name, matrix, shape) for each
// (the matrices are row-major, so each is its tensor in C order); `jumped` (U8 [B, H]) and
// `energy_var` (F64 [1]) are not matrices and are left to the caller. rollout_outputs is this plus
// those two; the Python module hands the matrices to numpy without copying them (O non-const).
template <class O, class Put>
void visit_rollout_matrices(O& o, const ModelConfig& c, Put&& put) {
  const int64_t B = o.B, H = o.H, D = c.latent_dim, K = c.num_charts;
  put("z_trajectory", o.z_trajectory, std::vector<int64_t>{B, H, D});
  put("momenta", o.momenta, std::vector<int64_t>{B, H, D});
  put("chart_logits", o.chart_logits, std::vector<int64_t>{B, H, K});
  put("phi_eff", o.phi_eff, std::vector<int64_t>{B, H, 1});
  put("router_weights_final", o.router_weights_final, std::vector<int64_t>{B, K});
  put("hodge_conservative_ratio", o.hodge_conservative_ratio, std::vector<int64_t>{B, H});
  put("hodge_solenoidal_ratio", o.hodge_solenoidal_ratio, std::vector<int64_t>{B, H});
  put("hodge_harmonic_ratio", o.hodge_harmonic_ratio, std::vector<int64_t>{B, H});
  put("hodge_harmonic_forces", o.hodge_harmonic_forces, std::vector<int64_t>{B, H, D});
}

}  // namespace cwm
