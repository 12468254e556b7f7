#include "losses/phase2_parts.hpp"

namespace cwm::phase2 {

void rollout_terms(const RolloutOutput<double>& o, const Phase2Batch& batch, Index D, Index K, LossResult& L) {
  L.terms["geodesic"] = loss::geodesic(o.z_trajectory, batch.z_targets, D);
  L.terms["chart_transition"] = loss::cross_entropy(o.chart_logits, batch.chart_targets, K);
  L.terms["momentum_reg"] = loss::momentum_reg(o.z_trajectory, o.momenta, D);
  L.terms["energy_conservation"] = o.energy_var;
  L.terms["hodge"] = loss::mean_square(o.hodge_harmonic_forces);
}

double curl_size_count(const RolloutOutput<double>& o, Index N) { return double(o.B) * double(o.H) * double(N); }

void add_total(const LossConfig& cfg, double curl_sum, double curl_count, LossResult& L) {
  L.terms["total"] = cfg.w_geodesic * L.terms["geodesic"] + cfg.w_chart_transition * L.terms["chart_transition"] +
                     cfg.w_momentum_reg * L.terms["momentum_reg"] + cfg.w_energy_conservation * L.terms["energy_conservation"] +
                     cfg.w_hodge * L.terms["hodge"] + cfg.w_screened_poisson * L.terms["screened_poisson"];
  if (cfg.w_curl_size > 0) {
    L.terms["curl_size"] = curl_sum / curl_count;
    L.terms["total"] += cfg.w_curl_size * L.terms["curl_size"];
  }
}

grad::RolloutSeeds rollout_term_seeds(const RolloutOutput<double>& o, const Phase2Batch& batch, const LossConfig& cfg,
                                      Index D, Index K, Index N, double curl_count) {
  const Index B = o.B;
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
  if (cfg.w_curl_size > 0) seeds.dcurl_size = cfg.w_curl_size / curl_count;
  return seeds;
}

PoissonStencil poisson_stencil(const RolloutOutput<double>& o, const Phase2Batch& batch, const ModelConfig& c,
                               NoiseSource<double>& noise) {
  PoissonStencil s;
  s.sample = poisson_sample(o, batch, c.latent_dim, noise);
  const Mat<double> rw_points = poisson_router_weights(o.router_weights_final, s.sample, o.H, c.version);
  s.stencil = loss::laplacian_stencil(s.sample.points, s.sample.probes, loss::kLaplacianEps);
  s.rw_rep = rw_points.replicate(s.stencil.rows() / rw_points.rows(), 1);
  s.n_probes = Index(s.sample.probes.size());
  s.Mp = s.sample.points.rows();
  return s;
}

double screened_poisson_term(const PoissonStencil& s, const Vec<double>& V_all, const LossConfig& cfg, Vec<double>* dV_all) {
  const PoissonSample<double>& ps = s.sample;
  const loss::LaplacianEstimate<double> est = loss::laplacian_from_stencil(ps.points, V_all, s.n_probes, loss::kLaplacianEps);
  const double kappa2 = cfg.wm_screening_kappa * cfg.wm_screening_kappa;
  const Vec<double> rho = geom::distance(ps.points, ps.targets);
  const Vec<double> R = (-est.laplacian.array() + kappa2 * est.value.array() - rho.array()).matrix();
  if (dV_all) {  // the points are constants: only V carries the gradient
    const Vec<double> dR = (2.0 * cfg.w_screened_poisson / double(s.Mp)) * R;
    *dV_all = Vec<double>::Zero(V_all.rows());
    loss::laplacian_from_stencil_vjp(ps.points, s.n_probes, loss::kLaplacianEps, Vec<double>(-dR), Vec<double>(kappa2 * dR), *dV_all);
  }
  return R.squaredNorm() / double(s.Mp);
}

}  // namespace cwm::phase2
