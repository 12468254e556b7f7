// phase2_loss_and_grad_per_sample: per-sample taped rollouts, gathered outputs, the loss on
// them, per-point critic and per-sample rollout reverse passes, and the fixed-order sum.
#include "losses/phase2_per_sample.hpp"

#include <stdexcept>

#include "grad/rollout_tape.hpp"
#include "grad/spectral_training.hpp"
#include "losses/phase2_parts.hpp"
#include "random/philox.hpp"

namespace cwm {

GradientReduction parse_gradient_reduction(const std::string& s) {
  if (s == "batched") return GradientReduction::Batched;
  if (s == "per-sample") return GradientReduction::PerSample;
  throw InputError("unknown gradient reduction '" + s + "' (known: batched, per-sample)");
}
const char* gradient_reduction_name(GradientReduction r) {
  return r == GradientReduction::Batched ? "batched" : "per-sample";
}

namespace {

using Mx = Mat<double>;

// Rows first_row, first_row + 1, ... of the draws of PhiloxNoise(seed, call): a sample's share
// of its batch's stream (PhiloxNoise's draw is a pure function of (seed, call, row, column)).
class PhiloxRows final : public NoiseSource<double> {
 public:
  PhiloxRows(PhiloxStream s, Index first_row) : s_(s), first_row_(first_row) {}
  void normal(Mx& xi) override {
    for (Index b = 0; b < xi.rows(); ++b)
      for (Index d = 0; d < xi.cols(); ++d) xi(b, d) = philox_normal(s_.seed, s_.call, std::uint64_t(first_row_ + b), std::uint64_t(d));
    ++s_.call;
  }
  std::uint64_t calls() const { return s_.call; }

 private:
  PhiloxStream s_;
  Index first_row_;
};

// The rollout outputs the loss reads, in the order of a sample's record.
template <class Out, class F>
void for_each_loss_output(Out& o, F&& f) {
  f(o.z_trajectory), f(o.momenta), f(o.chart_logits), f(o.hodge_harmonic_forces), f(o.router_weights_final), f(o.energy);
}

// Every rank's items of n, gathered: item i's `width` values at [i * width, (i + 1) * width).
// `mine` holds the rank's block (Shard::block) in item order.
std::vector<double> gather_items(const Shard& shard, const std::vector<double>& mine, std::size_t n, std::size_t width,
                                 const char* what) {
  const auto [first, last] = shard.block(n);
  if (mine.size() != (last - first) * width) throw std::logic_error(std::string("per-sample reduction: bad local ") + what);
  std::vector<double> all = shard.allgather(mine);
  if (all.size() != n * width)
    throw std::logic_error(std::string("per-sample reduction: the exchange of ") + what + " returned " + std::to_string(all.size()) +
                           " values, expected " + std::to_string(n * width));
  return all;
}

// A gradient set as one vector (Gradients::visit order) and back.
void append_gradient(Gradients& g, std::vector<double>& out) {
  g.visit([&](const std::string&, Mx& t, const std::vector<int64_t>&) { out.insert(out.end(), t.data(), t.data() + t.size()); });
}
std::size_t gradient_size(const ModelConfig& c, const WorldModelParams<double>& w) {
  Gradients g(c, w);
  std::vector<double> v;
  append_gradient(g, v);
  return v.size();
}
void assign_gradient(const std::vector<double>& v, Gradients& g) {
  std::size_t at = 0;
  g.visit([&](const std::string&, Mx& t, const std::vector<int64_t>&) {
    std::copy(v.begin() + std::ptrdiff_t(at), v.begin() + std::ptrdiff_t(at + std::size_t(t.size())), t.data());
    at += std::size_t(t.size());
  });
}

// The stencil rows of Poisson point i ((2n + 3) blocks of Mp rows): rows i, i + Mp, ...
Mx point_rows(const Mx& stencil_rows, Index i, Index Mp) {
  const Index S = stencil_rows.rows() / Mp;
  Mx r(S, stencil_rows.cols());
  for (Index j = 0; j < S; ++j) r.row(j) = stencil_rows.row(j * Mp + i);
  return r;
}

// Row b of every non-empty cotangent.
grad::RolloutSeeds sample_seeds(const grad::RolloutSeeds& s, Index b) {
  const auto row = [b](const Mx& m) { return m.size() == 0 ? Mx() : Mx(m.row(b)); };
  grad::RolloutSeeds r;
  r.dz_trajectory = row(s.dz_trajectory), r.dmomenta = row(s.dmomenta), r.dchart_logits = row(s.dchart_logits);
  r.dphi_eff = row(s.dphi_eff), r.dharmonic = row(s.dharmonic), r.denergy = row(s.denergy);
  r.drouter_weights_final = row(s.drouter_weights_final);
  r.dcurl_size = s.dcurl_size;
  return r;
}

}  // namespace

LossResult phase2_loss_and_grad_per_sample(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                           PhiloxStream& noise, Gradients* grad, RotationVariant rotation, const Shard& shard) {
  const ModelConfig& c = m.config();
  validate_phase2_batch(batch, c);
  if (shard.size < 1 || shard.rank < 0 || shard.rank >= shard.size)
    throw std::logic_error("per-sample reduction: rank " + std::to_string(shard.rank) + " of " + std::to_string(shard.size));
  const Index D = c.latent_dim, K = c.num_charts, N = c.n_refine_steps, B = batch.B(), H = batch.z_targets.cols() / D;
  const bool penalty = cfg.w_curl_size > 0;
  const grad::ModelPlans P = grad::form_plans(c, m.params());
  const grad::StepConstants k = grad::step_constants(phase2_step_params(m, rotation));

  // 1. This rank's samples, each its own taped rollout on its rows of the batch's draws.
  const auto [b0, b1] = shard.block(std::size_t(B));
  std::vector<grad::RolloutTape> tapes;
  std::vector<double> records;
  for (std::size_t b = b0; b < b1; ++b) {
    const Index r = Index(b);
    PhiloxRows rows(noise, r);
    tapes.push_back(grad::rollout_forward(m, P, Mx(batch.z0.row(r)), Mx(batch.actions.row(r)), Mx(batch.rw0.row(r)), rows, k));
    for_each_loss_output(tapes.back().out, [&](const Mx& x) { records.insert(records.end(), x.data(), x.data() + x.size()); });
    records.push_back(penalty ? grad::curl_size_sum(tapes.back(), k) : 0.0);
    records.push_back(double(rows.calls()));  // the draw after the rollout's, the same for every sample
  }
  // 2. The batch's outputs in batch order, on every rank.
  RolloutOutput<double> all;
  all.B = B, all.H = H;
  all.z_trajectory.resize(B, H * D), all.momenta.resize(B, H * D), all.chart_logits.resize(B, H * K);
  all.hodge_harmonic_forces.resize(B, H * D), all.router_weights_final.resize(B, K), all.energy.resize(B, H * N);
  std::size_t width = 2;  // + the sample's curl-size sum and draw counter
  for_each_loss_output(all, [&](const Mx& x) { width += std::size_t(x.cols()); });
  const std::vector<double> gathered = gather_items(shard, records, std::size_t(B), width, "rollout outputs");
  std::vector<double> curl_sums(static_cast<std::size_t>(B));
  for (Index b = 0; b < B; ++b) {
    const double* at = gathered.data() + std::size_t(b) * width;
    for_each_loss_output(all, [&](Mx& x) {
      for (Index j = 0; j < x.cols(); ++j) x(b, j) = *at++;
    });
    curl_sums[std::size_t(b)] = *at;
  }
  const std::uint64_t rollout_calls = std::uint64_t(gathered[width - 1]);  // sample 0's (exact: below 2^53)
  all.energy_var = loss::mean_row_variance(loss::flatten_steps(all.energy, N));
  double curl_sum = 0;
  for (double s : curl_sums) curl_sum += s;

  // 3. The Poisson sample from the draws after the rollout's, and the critic point by point.
  PhiloxNoise<double> after(noise.seed, rollout_calls);
  const phase2::PoissonStencil ps = phase2::poisson_stencil(all, batch, c, after);
  noise.call = after.calls();
  const Index Mp = ps.Mp, S = ps.stencil.rows() / Mp;
  const auto [p0, p1] = shard.block(std::size_t(Mp));
  std::vector<grad::FieldEval> critic(p1 - p0);
  std::vector<double> values;
  for (std::size_t i = p0; i < p1; ++i) {
    const Mx V = grad::critic_forward(P, point_rows(ps.stencil, Index(i), Mp), point_rows(ps.rw_rep, Index(i), Mp), &critic[i - p0]);
    values.insert(values.end(), V.data(), V.data() + V.size());
  }
  const std::vector<double> V_points = gather_items(shard, values, std::size_t(Mp), std::size_t(S), "critic values");
  Vec<double> V_all(S * Mp);
  for (Index i = 0; i < Mp; ++i)
    for (Index j = 0; j < S; ++j) V_all(j * Mp + i) = V_points[std::size_t(i * S + j)];

  LossResult L;
  phase2::rollout_terms(all, batch, D, K, L);
  Vec<double> dV_all;
  L.terms["screened_poisson"] = phase2::screened_poisson_term(ps, V_all, cfg, grad ? &dV_all : nullptr);
  const double curl_count = phase2::curl_size_count(all, N);
  phase2::add_total(cfg, curl_sum, curl_count, L);
  if (!grad) return L;

  // 4. The critic's reverse pass per point: a gradient vector each, and its stencil rows' d rw.
  const std::size_t G = gradient_size(c, m.params());
  std::vector<double> unit_grads;  // this rank's points', then its samples'
  std::vector<double> drw_mine;
  for (std::size_t i = p0; i < p1; ++i) {
    grad::PlanGrads pg(P);
    Mx dV(S, 1);
    for (Index j = 0; j < S; ++j) dV(j, 0) = dV_all(j * Mp + Index(i));
    Mx drw = Mx::Zero(S, K);
    grad::critic_backward(P, critic[i - p0], point_rows(ps.rw_rep, Index(i), Mp), dV, pg,
                          phase2::kPoissonRouterWeightsCarryGradient ? &drw : nullptr);
    Gradients g(c, m.params());
    grad::plans_backward(P, pg, g);
    append_gradient(g, unit_grads);
    drw_mine.insert(drw_mine.end(), drw.data(), drw.data() + drw.size());
  }
  grad::RolloutSeeds seeds = phase2::rollout_term_seeds(all, batch, cfg, D, K, N, curl_count);
  if (phase2::kPoissonRouterWeightsCarryGradient) {
    const std::vector<double> drw_points = gather_items(shard, drw_mine, std::size_t(Mp), std::size_t(S * K), "critic chart-weight cotangents");
    Mx drw_rep(S * Mp, K);
    for (Index i = 0; i < Mp; ++i)  // point i's [S, K] block, column-major as Eigen stores it
      for (Index kk = 0; kk < K; ++kk)
        for (Index j = 0; j < S; ++j) drw_rep(j * Mp + i, kk) = drw_points[std::size_t(i * S * K + kk * S + j)];
    seeds.drouter_weights_final = poisson_router_weights_vjp(drw_rep, ps.sample.index, B, H, c.version);
  }

  // 5. The rollout's reverse pass per sample with its cotangent rows.
  for (std::size_t b = b0; b < b1; ++b) {
    grad::PlanGrads pg(P);
    grad::rollout_backward(P, k, tapes[b - b0], sample_seeds(seeds, Index(b)), pg);
    Gradients g(c, m.params());
    grad::plans_backward(P, pg, g);
    append_gradient(g, unit_grads);
  }

  // 6. Every unit's vector on every rank, added in the fixed order: points, then samples.
  const std::vector<double> units = shard.allgather(unit_grads);
  if (units.size() != (std::size_t(Mp) + std::size_t(B)) * G)
    throw std::logic_error("per-sample reduction: the exchange of gradients returned " + std::to_string(units.size()) + " values");
  std::vector<const double*> point_grad(static_cast<std::size_t>(Mp)), sample_grad(static_cast<std::size_t>(B));
  std::size_t at = 0;
  for (int r = 0; r < shard.size; ++r) {
    const auto [q0, q1] = Shard::block(std::size_t(Mp), r, shard.size);
    for (std::size_t i = q0; i < q1; ++i, at += G) point_grad[i] = units.data() + at;
    const auto [s0, s1] = Shard::block(std::size_t(B), r, shard.size);
    for (std::size_t b = s0; b < s1; ++b, at += G) sample_grad[b] = units.data() + at;
  }
  std::vector<double> sum(G, 0.0);
  for (const std::vector<const double*>* part : {&point_grad, &sample_grad})
    for (const double* v : *part)
      for (std::size_t j = 0; j < G; ++j) sum[j] += v[j];
  *grad = Gradients(c, m.params());
  assign_gradient(sum, *grad);
  return L;
}

LossResult phase2_loss_and_grad_per_sample(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                           PhiloxStream& noise, Gradients* grad, SpectralMode mode,
                                           RotationVariant rotation, const Shard& shard) {
  LossResult r = phase2_loss_and_grad_per_sample(static_cast<const WorldModel<double>&>(m), batch, cfg, noise, grad, rotation, shard);
  if (mode == SpectralMode::Train) spectral_write_back(m);
  return r;
}

}  // namespace cwm
