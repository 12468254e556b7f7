#include "grad/rollout_tape.hpp"

#include "geometry/poincare_backward.hpp"
#include "loss_terms/curl_size.hpp"
#include "loss_terms/terms.hpp"

namespace cwm::grad {

RolloutTape rollout_forward(const WorldModel<double>& m, const ModelPlans& P, const M& z0, const M& actions, const M& rw0,
                            NoiseSource<double>& noise) {
  return rollout_forward(m, P, z0, actions, rw0, noise, step_constants(reference_step_params(m)));
}

double curl_size_sum(const RolloutTape& tape, const StepConstants& k) {
  double acc = 0;
  if (!k.rotation) return acc;
  for (const HorizonRecord& r : tape.steps)
    for (size_t s = 0; s < r.seg.n(); ++s) acc += loss::curl_size_sum(r.seg.z(s), r.seg.steps[s].curl.F, k.h, k.beta);
  return acc;
}

RolloutTape rollout_forward(const WorldModel<double>& m, const ModelPlans& P, const M& z0, const M& actions, const M& rw0,
                            NoiseSource<double>& noise, const StepConstants& k) {
  const ModelConfig& c = m.config();
  const Index B = z0.rows(), D = c.latent_dim, A = c.action_width(), K = c.num_charts, N = c.n_refine_steps;
  const Index H = actions.cols() / A;
  RolloutTape tape;
  RolloutOutput<double>& o = tape.out;
  o.B = B, o.H = H;
  o.z_trajectory.resize(B, H * D), o.momenta.resize(B, H * D), o.chart_logits.resize(B, H * K);
  o.jumped.assign(size_t(B * H), 0);
  o.phi_eff.resize(B, H), o.hodge_harmonic_forces.resize(B, H * D);
  o.hodge_conservative_ratio.resize(B, H), o.hodge_solenoidal_ratio.resize(B, H), o.hodge_harmonic_ratio.resize(B, H);
  o.energy.resize(B, H * N);

  tape.z0 = z0;
  tape.p0 = momentum_init_forward(P, z0);
  M z = z0, p = tape.p0, rw = rw0;
  const M& centers = m.params().chart_predictor.chart_tok.chart_centers;
  tape.steps.resize(size_t(H));
  for (Index t = 0; t < H; ++t) {
    HorizonRecord& r = tape.steps[size_t(t)];
    r.a = actions.middleCols(t * A, A);
    r.rw_in = rw, r.z_in = z, r.p_in = p;
    chart_forward(P, z, r.a, rw, r.chart);
    o.chart_logits.middleCols(t * K, K) = r.chart.att.out;
    r.jump_target.assign(size_t(B), -1);
    if (c.use_jump) {
      // As conditional_jump: in V1, V_z is phi of the last sub-step (at the same z and rw) after t = 0.
      const M L = t > 0 && m.jump_value_is_phi() ? m.boltzmann_logits(z, rw, &tape.steps[size_t(t - 1)].seg.evals.back().phi)
                                                 : m.boltzmann_logits(z, rw);
      r.z_jump = M::Zero(B, D);
      for (Index b = 0; b < B; ++b) {
        const Index target = row_argmax(L, b);
        if (row_argmax(rw, b) == target) continue;
        r.jump_target[size_t(b)] = target;
        o.jumped[size_t(b * H + t)] = 1;
        const M zj = geom::project_to_ball(M(centers.row(target)));
        r.z_jump.row(b) = zj.row(0);
        z.row(b) = zj.row(0);
        p.row(b) = momentum_init_forward(P, zj).row(0);
      }
      r.rw = softmax_rows(r.chart.att.out);
    } else {
      r.rw = rw;
    }
    rw = r.rw;
    r.seg = segment_forward(P, k, z, p, r.a, rw, int(N), noise);
    const Segment& seg = r.seg;
    for (Index s = 0; s < N; ++s) {
      const M& zs = seg.z(size_t(s) + 1);
      const M& ps = seg.p[size_t(s) + 1];
      const V gi = geom::g_inv(zs), p2 = geom::sq_norms(ps);
      for (Index b = 0; b < B; ++b) o.energy(b, t * N + s) = seg.phi(size_t(s) + 1)(b, 0) + 0.5 * gi(b) * p2(b);
    }
    z = seg.z(size_t(N)), p = seg.p[size_t(N)];
    const HodgeDiagnostics<double>& hodge = seg.steps.back().hodge;
    o.z_trajectory.middleCols(t * D, D) = z;
    o.momenta.middleCols(t * D, D) = p;
    o.phi_eff.col(t) = seg.phi(size_t(N)).col(0);
    o.hodge_conservative_ratio.col(t) = hodge.conservative_ratio;
    o.hodge_solenoidal_ratio.col(t) = hodge.solenoidal_ratio;
    o.hodge_harmonic_ratio.col(t) = hodge.harmonic_ratio;
    o.hodge_harmonic_forces.middleCols(t * D, D) = hodge.harmonic;
  }
  o.router_weights_final = rw;
  // energy_var as rollout() computes it.
  double acc = 0;
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) {
      double mean = 0;
      for (Index s = 0; s < N; ++s) mean += o.energy(b, t * N + s);
      mean /= double(N);
      double var = 0;
      for (Index s = 0; s < N; ++s) {
        const double e = o.energy(b, t * N + s) - mean;
        var += e * e;
      }
      acc += var / double(N - 1);
    }
  o.energy_var = acc / double(B * H);
  return tape;
}

void softmax_rows_backward(const M& y, const M& dy, M& dx) {
  for (Index b = 0; b < y.rows(); ++b) {
    const double s = y.row(b).dot(dy.row(b));
    dx.row(b) += (y.row(b).array() * (dy.row(b).array() - s)).matrix();
  }
}

namespace {
M block_or_empty(const M& m, Index col, Index width) { return m.size() ? M(m.middleCols(col, width)) : M(); }
}  // namespace

void rollout_backward(const ModelPlans& P, const StepConstants& k, const RolloutTape& tape, const RolloutSeeds& seeds,
                      PlanGrads& pg) {
  const ModelConfig& c = *P.cfg;
  const Index B = tape.z0.rows(), D = c.latent_dim, K = c.num_charts, N = c.n_refine_steps;
  const Index H = Index(tape.steps.size());
  const M& centers = P.w->chart_predictor.chart_tok.chart_centers;
  M dz = M::Zero(B, D), dp = M::Zero(B, D);
  M drw = seeds.drouter_weights_final.size() ? seeds.drouter_weights_final : M(M::Zero(B, K));
  for (Index t = H; t-- > 0;) {
    const HorizonRecord& r = tape.steps[size_t(t)];
    const Segment& seg = r.seg;
    SegmentSeeds ss;
    ss.resize(size_t(N));
    ss.dcurl_size = seeds.dcurl_size;
    M dzN = dz, dpN = dp;
    if (seeds.dz_trajectory.size()) dzN += seeds.dz_trajectory.middleCols(t * D, D);
    if (seeds.dmomenta.size()) dpN += seeds.dmomenta.middleCols(t * D, D);
    ss.dz[size_t(N)] = dzN, ss.dp[size_t(N)] = dpN;
    if (seeds.dphi_eff.size()) ss.dphi[size_t(N)] = seeds.dphi_eff.col(t);
    ss.dharmonic[size_t(N) - 1] = block_or_empty(seeds.dharmonic, t * D, D);
    if (seeds.denergy.size()) {
      for (Index s = 0; s < N; ++s) {
        const size_t i = size_t(s) + 1;
        M dzs = M::Zero(B, D), dps = M::Zero(B, D);
        V dph = V::Zero(B);
        loss::hamiltonian_vjp(seg.z(i), seg.p[i], V(seeds.denergy.col(t * N + s)), dzs, dps, dph);
        if (ss.dz[i].size()) dzs += ss.dz[i];
        if (ss.dp[i].size()) dps += ss.dp[i];
        ss.dz[i] = dzs, ss.dp[i] = dps;
        ss.dphi[i] = ss.dphi[i].size() ? M(ss.dphi[i] + dph) : M(dph);
      }
    }
    M dz_post, dp_post;
    M drw_seg = drw;  // rw after the jump feeds the segment, the next chart logits and (at t = H-1) the output
    segment_backward(P, k, seg, ss, pg, dz_post, dp_post, &drw_seg);
    M dlogits = seeds.dchart_logits.size() ? M(seeds.dchart_logits.middleCols(t * K, K)) : M(M::Zero(B, K));
    M dz_in = dz_post, dp_in = dp_post, drw_in = M::Zero(B, K);
    if (c.use_jump) {
      softmax_rows_backward(r.rw, drw_seg, dlogits);
      for (Index b = 0; b < B; ++b) {
        const Index target = r.jump_target[size_t(b)];
        if (target < 0) continue;
        const M zj = r.z_jump.row(b);
        M dzj = dz_post.row(b);
        momentum_init_backward(P, zj, M(dp_post.row(b)), pg, &dzj);
        M dc = M::Zero(1, D);
        geom::project_to_ball_vjp(M(centers.row(target)), dzj, dc);
        pg.dchart_centers.row(target) += dc.row(0);
        dz_in.row(b).setZero();
        dp_in.row(b).setZero();
      }
    } else {
      drw_in += drw_seg;
    }
    chart_backward(P, r.chart, r.a, r.rw_in, dlogits, pg, &dz_in, &drw_in);
    dz = std::move(dz_in), dp = std::move(dp_in), drw = std::move(drw_in);
  }
  momentum_init_backward(P, tape.z0, dp, pg, nullptr);
}

}  // namespace cwm::grad
