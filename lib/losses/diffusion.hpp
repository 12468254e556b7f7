// The Phase-2 geodesic-diffusion loss (REFERENCE.md 6, design 7 "Supervised Geodesic Diffusion")
// and its gradient with respect to every trainable weight.
//
// Over the pairs t = 0..T-2 of a latent sequence: the chart cross-entropy of
// chart_predictor(z_t, a_t, rw_t) against K_{t+1} on every sample; on the samples with
// K_t = K_{t+1}, a deterministic supervised integration of N' = wm_diffusion_substeps BAOAB steps
// from (z_t, p_target_0) compared against the geodesic waypoints z_t -> z_{t+1}. Pair losses are
// averaged over the pairs that had a same-chart sample; the reported position, endpoint,
// momentum_target, hodge_perp and energy_conservation are those pair averages.
//
// Terms: position, endpoint, momentum_target, hodge_perp, energy_conservation, chart_transition,
// total, and the diagnostics (not differentiated) geo_miss, chart_accuracy, hodge_cons,
// hodge_sol, hodge_harm, mean_momentum, mean_phi_eff, n_same_chart_pairs, same_chart_frac.
#pragma once
#include <vector>

#include "grad/gradients.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_result.hpp"
#include "model/world_model.hpp"

namespace cwm {

struct DiffusionBatch {
  Mat<double> z_all;    // [B, T*D]
  Mat<double> rw_all;   // [B, T*K]
  std::vector<int> K_all;  // [B*T], (b, t) row-major
  Mat<double> actions;  // [B, T'*A] with T' >= T-1 (action a_t drives pair t)
  Index B() const { return z_all.rows(); }
};

template <class T>
LossValues<T> diffusion_loss(const WorldModel<T>& m, const DiffusionBatch& batch, const LossConfig& cfg);

LossResult diffusion_loss_and_grad(const WorldModel<double>& m, const DiffusionBatch& batch, const LossConfig& cfg,
                                   Gradients* grad);
LossResult diffusion_loss_and_grad(WorldModel<double>& m, const DiffusionBatch& batch, const LossConfig& cfg,
                                   Gradients* grad, SpectralMode mode);

}  // namespace cwm
