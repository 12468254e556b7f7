// The world model's forward rollout, conditional jump and supervised integration
// (REFERENCE.md 4), driven by the integrator library's Stepper with any scheme.
#pragma once
#include <vector>

#include "model/world_model_field.hpp"
#include "integrators/schemes/integrate.hpp"
#include "model/hodge_observer.hpp"
#include "model/world_model.hpp"

namespace cwm {

// The stepper parameters of a model configuration with the reference's variants.
inline StepParams reference_step_params(const ModelConfig& c) {
  const CflBounds cfl = cfl_bounds(c.min_length, c.dt, c.gamma_friction, c.T_c, c.latent_dim);
  StepParams p;
  p.h = c.dt;
  p.gamma = c.gamma_friction;
  p.T_c = c.T_c;
  p.beta_curl = c.beta_curl;
  p.F_max = cfl.F_max;
  p.V_alg = cfl.V_alg;
  p.cf_max = cfl.cf_max;
  p.rotation_on = c.use_boris;
  p.risk_metric_alpha = c.risk_metric_alpha;
  return p;
}

template <class T>
StepParams reference_step_params(const WorldModel<T>& m) {
  return reference_step_params(m.config());
}

template <class T>
struct JumpResult {
  Mat<T> z, p, chart_logits, rw;
  std::vector<bool> jumped;
};

// The conditional jump: Boltzmann argmax against argmax rw; jumpers teleport to the projected
// target center with fresh momentum; rw <- softmax(chart_logits) for everyone.
template <class T>
JumpResult<T> conditional_jump(const WorldModel<T>& m, const Mat<T>& z, const Mat<T>& p, const Mat<T>& a,
                               const Mat<T>& rw, const Mat<T>* value_z = nullptr) {
  JumpResult<T> r{z, p, m.chart_logits(z, a, rw), {}, {}};
  const Mat<T> L = m.boltzmann_logits(z, rw, value_z);
  const Mat<T>& centers = m.params().chart_predictor.chart_tok.chart_centers;
  r.jumped.assign(z.rows(), false);
  for (Index b = 0; b < z.rows(); ++b) {
    const Index target = row_argmax(L, b);
    if (row_argmax(rw, b) == target) continue;
    r.jumped[b] = true;
    const Mat<T> zj = geom::project_to_ball(Mat<T>(centers.row(target)));
    r.z.row(b) = zj.row(0);
    r.p.row(b) = m.momentum_init(zj).row(0);
  }
  r.rw = softmax_rows(r.chart_logits);
  return r;
}

template <class T>
struct RolloutOutput {
  Index B = 0, H = 0;
  Mat<T> z_trajectory, momenta;  // [B, H*D]
  Mat<T> chart_logits;           // [B, H*K]
  std::vector<uint8_t> jumped;   // [B*H]
  Mat<T> phi_eff;                // [B, H]
  Mat<T> hodge_conservative_ratio, hodge_solenoidal_ratio, hodge_harmonic_ratio;  // [B, H]
  Mat<T> hodge_harmonic_forces;  // [B, H*D]
  Mat<T> router_weights_final;   // [B, K]
  Mat<T> energy;                 // [B, H*N]  E_s after every sub-step
  T energy_var = T(0);
};

// forward(z0 [B, D], actions [B, H*A], rw0 [B, K]) with every thermostat draw from `noise`
// (A = action_width(): C in V2).
// `observer` sees every sub-step of the H * N steps (integrators/schemes/step_observer.hpp).
// rollout_from is the same from a given momentum p0 instead of momentum_init(z0): the step-wise
// comparison of another implementation (check/check_rollout.hpp) restarts each horizon step from
// that implementation's (z, p, rw).
template <class T, class Observer = NoSubStepObserver>
RolloutOutput<T> rollout_from(const WorldModel<T>& m, const Mat<T>& z0, const Mat<T>& p0, const Mat<T>& actions,
                              const Mat<T>& rw0, NoiseSource<T>& noise, const Scheme& scheme = seed_scheme(),
                              std::optional<StepParams> params = std::nullopt, Observer&& observer = {}) {
  const ModelConfig& c = m.config();
  const Index B = z0.rows(), D = c.latent_dim, A = c.action_width(), K = c.num_charts, N = c.n_refine_steps;
  const Index H = actions.cols() / A;
  RolloutOutput<T> o;
  o.B = B, o.H = H;
  o.z_trajectory.resize(B, H * D), o.momenta.resize(B, H * D), o.chart_logits.resize(B, H * K);
  o.jumped.assign(B * H, 0);
  o.phi_eff.resize(B, H), o.hodge_harmonic_forces.resize(B, H * D);
  o.hodge_conservative_ratio.resize(B, H), o.hodge_solenoidal_ratio.resize(B, H), o.hodge_harmonic_ratio.resize(B, H);
  o.energy.resize(B, H * N);

  Stepper<T> stepper(scheme, params ? *params : reference_step_params(m));
  WorldModelField<T> field(m);
  Mat<T> z = z0, p = p0, rw = rw0, phi;
  // phi(z, rw) of the last sub-step: the jump's V_z at the same (z, rw) when the jump value is phi (V1)
  bool have_phi = false;
  HodgeDiagnostics<T> hodge;
  HodgeObserver<T> hodge_observer(hodge);
  ObserverList observers(hodge_observer, observer);
  for (Index t = 0; t < H; ++t) {
    const Mat<T> a = actions.middleCols(t * A, A);
    if (c.use_jump) {
      JumpResult<T> j = conditional_jump(m, z, p, a, rw, have_phi && m.jump_value_is_phi() ? &phi : nullptr);
      z = std::move(j.z), p = std::move(j.p), rw = std::move(j.rw);
      o.chart_logits.middleCols(t * K, K) = j.chart_logits;
      for (Index b = 0; b < B; ++b) o.jumped[b * H + t] = j.jumped[b];
    } else {
      o.chart_logits.middleCols(t * K, K) = m.chart_logits(z, a, rw);
    }
    field.set_context(rw, a);
    stepper.invalidate();
    integrate(stepper, z, p, field, noise, N, [&](const StepState<T>& st) {
      const Mat<T>& phi_s = st.phi();
      const Vec<T> gi = geom::g_inv(z), p2 = geom::sq_norms(p);
      for (Index b = 0; b < B; ++b) o.energy(b, t * N + st.step - 1) = phi_s(b, 0) + T(0.5) * gi(b) * p2(b);
    }, Phi::Evaluate, observers);
    phi = stepper.values(z, field).phi;
    have_phi = true;
    o.z_trajectory.middleCols(t * D, D) = z;
    o.momenta.middleCols(t * D, D) = p;
    o.phi_eff.col(t) = phi.col(0);
    o.hodge_conservative_ratio.col(t) = hodge.conservative_ratio;
    o.hodge_solenoidal_ratio.col(t) = hodge.solenoidal_ratio;
    o.hodge_harmonic_ratio.col(t) = hodge.harmonic_ratio;
    o.hodge_harmonic_forces.middleCols(t * D, D) = hodge.harmonic;
  }
  o.router_weights_final = rw;
  // energy_var: unbiased variance over the N sub-steps, averaged over b and t.
  T acc = T(0);
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t) {
      T mean = T(0);
      for (Index s = 0; s < N; ++s) mean += o.energy(b, t * N + s);
      mean /= T(double(N));
      T var = T(0);
      for (Index s = 0; s < N; ++s) {
        const T e = o.energy(b, t * N + s) - mean;
        var += e * e;
      }
      acc += var / T(double(N - 1));
    }
  o.energy_var = acc / T(double(B * H));
  return o;
}

template <class T, class Observer = NoSubStepObserver>
RolloutOutput<T> rollout(const WorldModel<T>& m, const Mat<T>& z0, const Mat<T>& actions, const Mat<T>& rw0,
                         NoiseSource<T>& noise, const Scheme& scheme = seed_scheme(),
                         std::optional<StepParams> params = std::nullopt, Observer&& observer = {}) {
  return rollout_from(m, z0, m.momentum_init(z0), actions, rw0, noise, scheme, params, std::forward<Observer>(observer));
}

template <class T>
struct SupervisedTrajectory {
  std::vector<Mat<T>> z, p;  // n + 1 entries [B, D], start included
  std::vector<Mat<T>> phi;   // n entries [B, 1]
  std::vector<HodgeDiagnostics<T>> hodge;  // n entries
};

// n deterministic steps (c2 = 0, cf_max kept) from (z, p) with action a and chart weights rw.
template <class T>
SupervisedTrajectory<T> supervised_integration(const WorldModel<T>& m, const Mat<T>& z0, const Mat<T>& p0,
                                               const Mat<T>& a, const Mat<T>& rw, int n,
                                               const Scheme& scheme = seed_scheme()) {
  StepParams par = reference_step_params(m);
  par.c2_override = 0.0;
  Stepper<T> stepper(scheme, par);
  WorldModelField<T> field(m);
  field.set_context(rw, a);
  ZeroNoise<T> noise;
  SupervisedTrajectory<T> tr;
  Mat<T> z = z0, p = p0;
  tr.z.push_back(z), tr.p.push_back(p);
  HodgeDiagnostics<T> h;
  integrate(stepper, z, p, field, noise, n, [&](const StepState<T>& st) {
    tr.phi.push_back(st.phi());
    tr.hodge.push_back(h);
    tr.z.push_back(z), tr.p.push_back(p);
  }, Phi::Evaluate, HodgeObserver<T>(h));
  return tr;
}

}  // namespace cwm
