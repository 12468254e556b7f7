// The Phase-2 rollout loss (REFERENCE.md 6) and its gradient with respect to every trainable
// weight, by hand-written reverse mode through the rollout.
//
//   total = w_geodesic geodesic + w_chart_transition chart_transition + w_momentum_reg momentum_reg
//         + w_energy_conservation energy_conservation + w_hodge hodge + w_screened_poisson screened_poisson
//
// The rollout is the model's forward(z0, actions, rw0) with the thermostat draws taken from
// `noise` in the rollout's order (TensorNoise replays the golden loss.input.noise). The screened
// Poisson probes and, when B*H > 64, the sub-sampling permutation come from the batch when given
// (loss.input.pde_probes / loss.input.pde_perm), otherwise from `noise` after the rollout's draws:
// one [M, 1] draw whose argsort is the permutation (only when M > 64), then three [M', D] draws
// whose signs are the Rademacher probes.
#pragma once
#include <optional>
#include <vector>

#include "grad/gradients.hpp"
#include "integrators/noise.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_result.hpp"
#include "model/world_model.hpp"

namespace cwm {

struct Phase2Batch {
  Mat<double> z0;         // [B, D]
  Mat<double> actions;    // [B, H*A]
  Mat<double> rw0;        // [B, K]
  Mat<double> z_targets;  // [B, H*D]
  std::vector<int> chart_targets;  // [B*H], (b, t) row-major, each in [0, K)
  std::optional<std::vector<Mat<double>>> pde_probes;  // 3 x [M', D] entries +-1 (M' = min(B*H, 64))
  std::optional<std::vector<int64_t>> pde_perm;        // permutation of 0..B*H-1 (first 64 used)
  Index B() const { return z0.rows(); }
};

// The loss terms: geodesic, chart_transition, momentum_reg, energy_conservation, hodge,
// screened_poisson, total. Templated so that ceres::Jet models give forward-mode derivatives.
template <class T>
LossValues<T> phase2_loss(const WorldModel<T>& m, const Phase2Batch& batch, const LossConfig& cfg, NoiseSource<T>& noise);

// The loss and, when `grad` is non-null, d total / d weight for every trainable weight
// (overwritten, not accumulated). Eval-mode spectral normalisation.
LossResult phase2_loss_and_grad(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad);

// Same; with SpectralMode::Train the final power-iteration vectors are written back into the
// model's _u buffers afterwards and the model is re-prepared.
LossResult phase2_loss_and_grad(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, SpectralMode mode);

}  // namespace cwm
