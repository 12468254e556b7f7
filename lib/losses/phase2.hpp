// The Phase-2 rollout loss (REFERENCE.md 6) and its gradient with respect to every trainable
// weight, by hand-written reverse mode through the rollout.
//
//   total = w_geodesic geodesic + w_chart_transition chart_transition + w_momentum_reg momentum_reg
//         + w_energy_conservation energy_conservation + w_hodge hodge + w_screened_poisson screened_poisson
//         [+ w_curl_size curl_size]
//
// curl_size (not the reference's; only when w_curl_size > 0, then also reported as a term) is
// the mean over samples, horizon steps and R sub-steps of ||T||_F^2 for the Boris generator
// T = (h/2) beta lambda^-2(z) F(z) each R sub-step rotates with (loss_terms/curl_size.hpp): a penalty
// on the size of the learned curl. With w_curl_size = 0 nothing of it is computed and the loss,
// every term and the gradient are the reference's bit for bit.
//
// `rotation` is the R sub-step's variant (integrators/substeps/rotation.hpp): boris-reference,
// the reference's, or one of the other trainable variants cayley and exp
// (grad::trainable_rotation_variants(); exp for double only, so not with ceres::Jet).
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
#include "random/noise.hpp"
#include "loss_terms/curl_size.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_result.hpp"
#include "losses/screened_poisson.hpp"
#include "loss_terms/terms.hpp"
#include "model/rollout.hpp"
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

// Checks the batch against the configuration (shapes, chart indices, probe entries, permutation);
// InputError with a one-line message otherwise.
void validate_phase2_batch(const Phase2Batch& batch, const ModelConfig& c);

// The screened-Poisson sample of a rollout: points, targets, probes (REFERENCE.md 6).
template <class T>
PoissonSample<T> poisson_sample(const RolloutOutput<T>& o, const Phase2Batch& batch, Index D, NoiseSource<T>& noise) {
  const Mat<T> pts = loss::flatten_steps(o.z_trajectory, D);
  const Mat<T> tgt = loss::flatten_steps(cast<T>(batch.z_targets), D);
  std::vector<Index> keep;
  const Index M = pts.rows();
  if (M > kPoissonMaxPoints) {
    std::vector<int64_t> perm;
    if (batch.pde_perm) {
      perm = *batch.pde_perm;
    } else {
      Mat<T> u(M, 1);
      noise.normal(u);
      perm = argsort_values(u);
    }
    keep.assign(perm.begin(), perm.begin() + kPoissonMaxPoints);
  } else {
    for (Index i = 0; i < M; ++i) keep.push_back(i);
  }
  PoissonSample<T> s;
  const Index Mk = Index(keep.size());
  s.points.resize(Mk, D), s.targets.resize(Mk, D);
  for (Index i = 0; i < Mk; ++i) {
    s.points.row(i) = detach(Mat<T>(pts.row(keep[size_t(i)])));
    s.targets.row(i) = tgt.row(keep[size_t(i)]);
  }
  s.index = keep;
  if (batch.pde_probes) {
    for (const Mat<double>& r : *batch.pde_probes) s.probes.push_back(cast<T>(r));
  } else {
    for (int k = 0; k < kPoissonProbes; ++k) {
      Mat<T> r(Mk, D);
      noise.normal(r);
      s.probes.push_back(rademacher_signs(r));
    }
  }
  return s;
}

// The rollout's step: the model's reference step with the given rotation variant.
template <class T>
StepParams phase2_step_params(const WorldModel<T>& m, RotationVariant rotation) {
  StepParams p = reference_step_params(m);
  p.rotation = rotation;
  return p;
}

// The loss terms: geodesic, chart_transition, momentum_reg, energy_conservation, hodge,
// screened_poisson, [curl_size,] total. Templated so that ceres::Jet models give forward-mode derivatives.
template <class T>
LossValues<T> phase2_loss(const WorldModel<T>& m, const Phase2Batch& batch, const LossConfig& cfg, NoiseSource<T>& noise,
                          RotationVariant rotation = RotationVariant::BorisReference) {
  const ModelConfig& c = m.config();
  validate_phase2_batch(batch, c);
  const Index D = c.latent_dim, K = c.num_charts;
  const StepParams sp = phase2_step_params(m, rotation);
  loss::CurlSizeObserver<T> curl_size;
  const bool penalty = cfg.w_curl_size > 0;
  const RolloutOutput<T> o =
      penalty ? rollout(m, cast<T>(batch.z0), cast<T>(batch.actions), cast<T>(batch.rw0), noise, seed_scheme(), sp, curl_size)
              : rollout(m, cast<T>(batch.z0), cast<T>(batch.actions), cast<T>(batch.rw0), noise, seed_scheme(), sp);
  LossValues<T> L;
  L.terms["geodesic"] = loss::geodesic(o.z_trajectory, cast<T>(batch.z_targets), D);
  L.terms["chart_transition"] = loss::cross_entropy(o.chart_logits, batch.chart_targets, K);
  L.terms["momentum_reg"] = loss::momentum_reg(o.z_trajectory, o.momenta, D);
  L.terms["energy_conservation"] = o.energy_var;
  L.terms["hodge"] = loss::mean_square(o.hodge_harmonic_forces);
  const PoissonSample<T> ps = poisson_sample(o, batch, D, noise);
  L.terms["screened_poisson"] = screened_poisson(m, ps, poisson_router_weights(o.router_weights_final, ps, o.H, c.version),
                                                 cfg.wm_screening_kappa);
  L.terms["total"] = T(cfg.w_geodesic) * L.terms["geodesic"] + T(cfg.w_chart_transition) * L.terms["chart_transition"] +
                     T(cfg.w_momentum_reg) * L.terms["momentum_reg"] +
                     T(cfg.w_energy_conservation) * L.terms["energy_conservation"] + T(cfg.w_hodge) * L.terms["hodge"] +
                     T(cfg.w_screened_poisson) * L.terms["screened_poisson"];
  if (penalty) {
    L.terms["curl_size"] = curl_size.mean();
    L.terms["total"] += T(cfg.w_curl_size) * L.terms["curl_size"];
  }
  return L;
}

// The loss and, when `grad` is non-null, d total / d weight for every trainable weight
// (overwritten, not accumulated). Eval-mode spectral normalisation.
LossResult phase2_loss_and_grad(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad,
                                RotationVariant rotation = RotationVariant::BorisReference);

// Same; with SpectralMode::Train the final power-iteration vectors are written back into the
// model's _u buffers afterwards and the model is re-prepared.
LossResult phase2_loss_and_grad(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, SpectralMode mode,
                                RotationVariant rotation = RotationVariant::BorisReference);

}  // namespace cwm
