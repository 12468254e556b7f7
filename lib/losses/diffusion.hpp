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
// total, and the diagnostics (not differentiated; definitions matched to the golden values):
//   geo_miss            = endpoint: mean d(z_pred_N', z_{t+1}) per pair, averaged over pairs
//   chart_accuracy      argmax chart_predictor = K_{t+1}, over every sample of every pair
//   hodge_cons/sol/harm the Hodge ratios of the last supervised step, mean over the pair's
//                       same-chart samples, averaged over pairs
//   mean_momentum       mean |p_pred_k| over k = 1..N' (not the start), averaged over pairs
//   mean_phi_eff        mean phi of the N' steps, averaged over pairs
//   n_same_chart_pairs  pairs with at least one same-chart sample
//   same_chart_frac     fraction of (sample, pair) with K_t = K_{t+1}
#pragma once
#include <vector>

#include "grad/gradients.hpp"
#include "losses/loss_config.hpp"
#include "losses/loss_result.hpp"
#include "loss_terms/terms.hpp"
#include "model/rollout.hpp"
#include "model/world_model.hpp"

namespace cwm {

struct DiffusionBatch {
  Mat<double> z_all;    // [B, T*D]
  Mat<double> rw_all;   // [B, T*K]
  std::vector<int> K_all;  // [B*T], (b, t) row-major
  Mat<double> actions;  // [B, T'*A] with T' >= T-1 (action a_t drives pair t)
  Index B() const { return z_all.rows(); }
};

// Shapes consistent with the configuration and each other, T >= 2, labels in range.
void validate_diffusion_batch(const DiffusionBatch& batch, const ModelConfig& c);

// The rows of `m` whose index is in `rows`.
template <class T>
Mat<T> select_rows(const Mat<T>& m, const std::vector<Index>& rows) {
  Mat<T> out(Index(rows.size()), m.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(Index(i)) = m.row(rows[i]);
  return out;
}

// The samples of pair t whose chart does not change (K_t = K_{t+1}).
std::vector<Index> same_chart_samples(const DiffusionBatch& batch, Index t);

// One pair's supervised terms on its same-chart samples (unweighted).
template <class T>
struct DiffusionPairTerms {
  T position, endpoint, momentum_target, hodge_perp, energy_conservation;
  // diagnostics over the same-chart samples: Hodge ratios of the last step, mean |p| over the
  // predicted steps, mean phi over the steps
  T hodge_cons, hodge_sol, hodge_harm, mean_momentum, mean_phi_eff;
};

// The supervised integration of one pair and its terms. z_t, z_next, a, rw: the same-chart rows.
template <class T>
DiffusionPairTerms<T> diffusion_pair_terms(const WorldModel<T>& m, const Mat<T>& z_t, const Mat<T>& z_next,
                                           const Mat<T>& a, const Mat<T>& rw, int n) {
  const double h = m.config().dt;
  const std::vector<Mat<T>> w = geom::geodesic_interpolation(z_t, z_next, n);
  const std::vector<Mat<T>> pt = geom::momentum_targets(w, h);
  const SupervisedTrajectory<T> tr = supervised_integration(m, z_t, pt[0], a, rw, n);
  const Index S = z_t.rows();
  DiffusionPairTerms<T> r;
  T pos = T(0), mom = T(0);
  for (int k = 0; k <= n; ++k) pos += geom::distance(tr.z[size_t(k)], w[size_t(k)]).sum();
  r.position = pos / T(double((n + 1) * S));
  r.endpoint = geom::distance(tr.z[size_t(n)], z_next).mean();
  for (int k = 1; k <= n; ++k) {
    const Vec<T> gi = geom::g_inv(tr.z[size_t(k)]);
    const Vec<T> e2 = geom::sq_norms(Mat<T>(tr.p[size_t(k)] - pt[size_t(k - 1)]));
    mom += (gi.array() * e2.array()).sum();
  }
  r.momentum_target = mom / T(double(n * S));
  r.hodge_perp = loss::mean_square(tr.hodge[size_t(n - 1)].harmonic);
  Mat<T> E(S, n);
  for (int k = 1; k <= n; ++k)
    E.col(k - 1) = loss::hamiltonian(tr.z[size_t(k)], tr.p[size_t(k)], Vec<T>(tr.phi[size_t(k - 1)].col(0)));
  r.energy_conservation = loss::mean_row_variance(E);
  const HodgeDiagnostics<T>& hl = tr.hodge[size_t(n - 1)];
  r.hodge_cons = hl.conservative_ratio.mean();
  r.hodge_sol = hl.solenoidal_ratio.mean();
  r.hodge_harm = hl.harmonic_ratio.mean();
  // |p| over the predicted steps 1..n (not the start), phi over all n steps.
  T pn = T(0), ph = T(0);
  for (int k = 1; k <= n; ++k) pn += geom::norms(tr.p[size_t(k)]).sum();
  for (int k = 0; k < n; ++k) ph += tr.phi[size_t(k)].sum();
  r.mean_momentum = pn / T(double(n * S));
  r.mean_phi_eff = ph / T(double(n * S));
  return r;
}

template <class T>
LossValues<T> diffusion_loss(const WorldModel<T>& m, const DiffusionBatch& batch, const LossConfig& cfg) {
  const ModelConfig& c = m.config();
  validate_diffusion_batch(batch, c);
  const Index B = batch.B(), D = c.latent_dim, K = c.num_charts, A = c.action_width();
  const Index Tn = batch.z_all.cols() / D;
  const int n = cfg.wm_diffusion_substeps;
  T ce = T(0), pos = T(0), end = T(0), mom = T(0), hp = T(0), en = T(0), pairs_total = T(0);
  double hc = 0, hs = 0, hh = 0, mm = 0, mp = 0, hits = 0, same = 0;
  int n_pairs = 0;
  for (Index t = 0; t + 1 < Tn; ++t) {
    const Mat<T> z_t = cast<T>(Mat<double>(batch.z_all.middleCols(t * D, D)));
    const Mat<T> z_n = cast<T>(Mat<double>(batch.z_all.middleCols((t + 1) * D, D)));
    const Mat<T> rw = cast<T>(Mat<double>(batch.rw_all.middleCols(t * K, K)));
    const Mat<T> a = cast<T>(Mat<double>(batch.actions.middleCols(t * A, A)));
    std::vector<int> next(static_cast<size_t>(B));
    for (Index b = 0; b < B; ++b) next[size_t(b)] = batch.K_all[size_t(b * Tn + t + 1)];
    const Mat<T> logits = m.chart_logits(z_t, a, rw);
    ce += loss::cross_entropy(logits, next, K);
    hits += loss::accuracy(logits, next, K) * double(B);
    const std::vector<Index> S = same_chart_samples(batch, t);
    same += double(S.size());
    if (S.empty()) continue;
    const DiffusionPairTerms<T> r =
        diffusion_pair_terms(m, select_rows(z_t, S), select_rows(z_n, S), select_rows(a, S), select_rows(rw, S), n);
    ++n_pairs;
    pos += r.position, end += r.endpoint, mom += r.momentum_target, hp += r.hodge_perp, en += r.energy_conservation;
    pairs_total += T(cfg.w_position) * r.position + T(cfg.w_endpoint) * r.endpoint +
                   T(cfg.w_momentum_target) * r.momentum_target + T(cfg.w_hodge_perp) * r.hodge_perp +
                   T(cfg.w_energy_conservation) * r.energy_conservation;
    hc += value_of(r.hodge_cons), hs += value_of(r.hodge_sol), hh += value_of(r.hodge_harm);
    mm += value_of(r.mean_momentum), mp += value_of(r.mean_phi_eff);
  }
  const double n_all = double(Tn - 1);
  const T np = T(double(std::max(n_pairs, 1)));
  LossValues<T> L;
  L.terms["chart_transition"] = ce / T(n_all);
  L.terms["position"] = pos / np;
  L.terms["endpoint"] = end / np;
  L.terms["momentum_target"] = mom / np;
  L.terms["hodge_perp"] = hp / np;
  L.terms["energy_conservation"] = en / np;
  L.terms["total"] = pairs_total / np + T(cfg.w_chart_transition) * L.terms["chart_transition"];
  L.terms["geo_miss"] = L.terms["endpoint"];
  const double dnp = double(std::max(n_pairs, 1));
  L.terms["chart_accuracy"] = T(hits / (n_all * double(B)));
  L.terms["hodge_cons"] = T(hc / dnp);
  L.terms["hodge_sol"] = T(hs / dnp);
  L.terms["hodge_harm"] = T(hh / dnp);
  L.terms["mean_momentum"] = T(mm / dnp);
  L.terms["mean_phi_eff"] = T(mp / dnp);
  L.terms["n_same_chart_pairs"] = T(double(n_pairs));
  L.terms["same_chart_frac"] = T(same / (n_all * double(B)));
  return L;
}

LossResult diffusion_loss_and_grad(const WorldModel<double>& m, const DiffusionBatch& batch, const LossConfig& cfg,
                                   Gradients* grad);
LossResult diffusion_loss_and_grad(WorldModel<double>& m, const DiffusionBatch& batch, const LossConfig& cfg,
                                   Gradients* grad, SpectralMode mode);

}  // namespace cwm
