#include "train/instruments.hpp"

#include "loss_terms/terms.hpp"

namespace cwm::train {

std::vector<std::pair<std::string, double>> Instruments::named() const {
  return {{"geodesic", geodesic},     {"geo_miss", geo_miss},     {"chart_accuracy", chart_accuracy},
          {"energy_var", energy_var}, {"hodge_cons", hodge_cons}, {"hodge_sol", hodge_sol},
          {"hodge_harm", hodge_harm}, {"mean_momentum", mean_momentum}};
}

Instruments instruments_of(const RolloutOutput<double>& o, const Phase2Batch& batch, const ModelConfig& c) {
  const Index D = c.latent_dim, K = c.num_charts;
  const Index B = o.B, H = o.H;
  Instruments r;
  r.geodesic = loss::geodesic(o.z_trajectory, batch.z_targets, D);
  r.geo_miss = geom::distance(Mat<double>(o.z_trajectory.rightCols(D)), Mat<double>(batch.z_targets.rightCols(D))).mean();
  r.chart_accuracy = loss::accuracy(o.chart_logits, batch.chart_targets, K);
  r.energy_var = o.energy_var;
  r.hodge_cons = o.hodge_conservative_ratio.mean();
  r.hodge_sol = o.hodge_solenoidal_ratio.mean();
  r.hodge_harm = o.hodge_harmonic_ratio.mean();
  r.mean_momentum = geom::norms(loss::flatten_steps(o.momenta, D)).sum() / double(B * H);
  return r;
}

Instruments evaluate_instruments(const WorldModel<double>& m, const Phase2Batch& batch, NoiseSource<double>& noise,
                                 RotationVariant rotation) {
  validate_phase2_batch(batch, m.config());
  return instruments_of(rollout(m, batch.z0, batch.actions, batch.rw0, noise, seed_scheme(), phase2_step_params(m, rotation)),
                        batch, m.config());
}

}  // namespace cwm::train
