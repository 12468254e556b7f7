// phase2_loss_and_grad: the taped rollout, the loss terms on its outputs, and the reverse pass.
#include "grad/rollout_tape.hpp"
#include "grad/spectral_training.hpp"
#include "losses/phase2.hpp"

namespace cwm {

namespace {
// Whether the screened-Poisson chart weights (V1: the batch mean of router_weights_final; V2: each
// point's own sample's row) carry gradient back into the rollout. The reference detaches only the points: with rw* detached the
// golden gradients of the jump cases are missed by up to 5e-3.
constexpr bool kPoissonRouterWeightsCarryGradient = true;
}  // namespace

LossResult phase2_loss_and_grad(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, RotationVariant rotation) {
  const ModelConfig& c = m.config();
  validate_phase2_batch(batch, c);
  const Index D = c.latent_dim, K = c.num_charts, N = c.n_refine_steps, B = batch.B();
  const grad::ModelPlans P = grad::form_plans(c, m.params());
  const grad::StepConstants k = grad::step_constants(phase2_step_params(m, rotation));
  const grad::RolloutTape tape = grad::rollout_forward(m, P, batch.z0, batch.actions, batch.rw0, noise, k);
  const RolloutOutput<double>& o = tape.out;

  LossResult L;
  L.terms["geodesic"] = loss::geodesic(o.z_trajectory, batch.z_targets, D);
  L.terms["chart_transition"] = loss::cross_entropy(o.chart_logits, batch.chart_targets, K);
  L.terms["momentum_reg"] = loss::momentum_reg(o.z_trajectory, o.momenta, D);
  L.terms["energy_conservation"] = o.energy_var;
  L.terms["hodge"] = loss::mean_square(o.hodge_harmonic_forces);

  // Screened Poisson through the same plans, keeping the critic's evaluation on the stencil.
  const PoissonSample<double> ps = poisson_sample(o, batch, D, noise);
  const Mat<double> rw_points = poisson_router_weights(o.router_weights_final, ps, o.H, c.version);
  const Mat<double> stencil = loss::laplacian_stencil(ps.points, ps.probes, loss::kLaplacianEps);
  const Mat<double> rw_rep = rw_points.replicate(stencil.rows() / rw_points.rows(), 1);
  grad::FieldEval critic;
  const Mat<double> V_all = grad::critic_forward(P, stencil, rw_rep, &critic);
  const Index n_probes = Index(ps.probes.size()), Mp = ps.points.rows();
  const loss::LaplacianEstimate<double> est = loss::laplacian_from_stencil(ps.points, Vec<double>(V_all.col(0)), n_probes, loss::kLaplacianEps);
  const double kappa2 = cfg.wm_screening_kappa * cfg.wm_screening_kappa;
  const Vec<double> rho = geom::distance(ps.points, ps.targets);
  const Vec<double> R = (-est.laplacian.array() + kappa2 * est.value.array() - rho.array()).matrix();
  L.terms["screened_poisson"] = R.squaredNorm() / double(Mp);

  L.terms["total"] = cfg.w_geodesic * L.terms["geodesic"] + cfg.w_chart_transition * L.terms["chart_transition"] +
                     cfg.w_momentum_reg * L.terms["momentum_reg"] + cfg.w_energy_conservation * L.terms["energy_conservation"] +
                     cfg.w_hodge * L.terms["hodge"] + cfg.w_screened_poisson * L.terms["screened_poisson"];
  const bool penalty = cfg.w_curl_size > 0;
  const double r_substeps = double(B) * double(o.H) * double(N);  // samples x horizon steps x R sub-steps
  if (penalty) {
    L.terms["curl_size"] = grad::curl_size_sum(tape, k) / r_substeps;
    L.terms["total"] += cfg.w_curl_size * L.terms["curl_size"];
  }
  if (!grad) return L;

  *grad = Gradients(c, m.params());
  grad::PlanGrads pg(P);
  grad::RolloutSeeds seeds;
  seeds.dz_trajectory = Mat<double>::Zero(B, o.z_trajectory.cols());
  seeds.dmomenta = Mat<double>::Zero(B, o.momenta.cols());
  loss::geodesic_vjp(o.z_trajectory, batch.z_targets, D, cfg.w_geodesic, seeds.dz_trajectory);
  loss::momentum_reg_vjp(o.z_trajectory, o.momenta, D, cfg.w_momentum_reg, seeds.dz_trajectory, seeds.dmomenta);
  seeds.dchart_logits = Mat<double>::Zero(B, o.chart_logits.cols());
  loss::cross_entropy_vjp(o.chart_logits, batch.chart_targets, K, cfg.w_chart_transition, seeds.dchart_logits);
  seeds.dharmonic = Mat<double>::Zero(B, o.hodge_harmonic_forces.cols());
  loss::mean_square_vjp(o.hodge_harmonic_forces, cfg.w_hodge, seeds.dharmonic);
  {  // energy_var = mean over (b, t) of var_s E[b, t*N + s]
    const Mat<double> E = loss::flatten_steps(o.energy, N);
    Mat<double> dE = Mat<double>::Zero(E.rows(), N);
    loss::mean_row_variance_vjp(E, cfg.w_energy_conservation, dE);
    seeds.denergy = loss::unflatten_steps(dE, B);
  }
  {  // screened Poisson: the points are constants, the weights (and rw*) carry the gradient
    const Vec<double> dR = (2.0 * cfg.w_screened_poisson / double(Mp)) * R;
    Vec<double> dV_all = Vec<double>::Zero(V_all.rows());
    loss::laplacian_from_stencil_vjp(ps.points, n_probes, loss::kLaplacianEps, Vec<double>(-dR), Vec<double>(kappa2 * dR), dV_all);
    Mat<double> drw_rep = Mat<double>::Zero(rw_rep.rows(), K);
    grad::critic_backward(P, critic, rw_rep, Mat<double>(dV_all), pg, kPoissonRouterWeightsCarryGradient ? &drw_rep : nullptr);
    if (kPoissonRouterWeightsCarryGradient)
      seeds.drouter_weights_final = poisson_router_weights_vjp(drw_rep, ps.index, B, o.H, c.version);
  }
  if (penalty) seeds.dcurl_size = cfg.w_curl_size / r_substeps;
  grad::rollout_backward(P, k, tape, seeds, pg);
  grad::plans_backward(P, pg, *grad);
  return L;
}

LossResult phase2_loss_and_grad(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, SpectralMode mode, RotationVariant rotation) {
  LossResult r = phase2_loss_and_grad(static_cast<const WorldModel<double>&>(m), batch, cfg, noise, grad, rotation);
  if (mode == SpectralMode::Train) spectral_write_back(m);
  return r;
}

}  // namespace cwm
