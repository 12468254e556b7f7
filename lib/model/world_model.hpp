// GeometricWorldModel (REFERENCE.md 3-4, and REFERENCE-v2.md 3-4 for the second reference
// version): the sub-modules over their attention plans, the Boltzmann jump logits, the
// conditional jump. The integration itself is the integrator library's (integrators/schemes/stepper.hpp);
// see model/rollout.hpp.
//
// Each sub-module's forward is written once, in its own header (potential_net.hpp, control.hpp,
// curl_field.hpp, chart_target.hpp, momentum_init.hpp, over the plans of model_plans.hpp), for
// every scalar and with an optional tape; this class calls them without one, the gradient tape
// (lib/grad/model_tape.cpp) with one.
//
// The two versions differ here in two places only: the control (V1: the attention field
// control_net; V2: control_lift(a), independent of z and rw) and the value the jump logits
// compare (V1: phi = Phi_eff; V2: the task value V).
#pragma once
#include <vector>

#include "core/scalar.hpp"
#include "geometry/poincare.hpp"
#include "model/config.hpp"
#include "model/chart_target.hpp"
#include "model/control.hpp"
#include "model/curl_field.hpp"
#include "model/force_terms.hpp"
#include "model/model_plans.hpp"
#include "model/momentum_init.hpp"
#include "model/params.hpp"
#include "model/potential_net.hpp"

namespace cwm {

template <class T>
class WorldModel {
 public:
  WorldModel(ModelConfig config, WorldModelParams<T> params) : cfg_(config), w_(std::move(params)) { prepare(); }

  const ModelConfig& config() const { return cfg_; }
  const WorldModelParams<T>& params() const { return w_; }
  // Mutable access for training and bind_chart_centers; call prepare() after any change.
  WorldModelParams<T>& mutable_params() { return w_; }

  // The batch-independent products the sub-modules evaluate through (model_plans.hpp).
  const WorldModelPlans<T>& plans() const { return plans_; }

  // Re-forms every batch-independent product from the current weights (eval-mode spectral norms).
  void prepare() {
    plans_ = form_world_model_plans<T>(cfg_, w_);
    // V_k = jump_value(c_k, one-hot_k) at the raw chart-predictor centers: batch independent.
    const Index K = cfg_.num_charts;
    const Mat<T>& centers = w_.chart_predictor.chart_tok.chart_centers;
    center_value_ = jump_value(centers, Mat<T>(Mat<T>::Identity(K, K))).col(0);
  }

  // CovariantPotentialNet: force [B, D] and phi [B, 1] at z with chart weights rw [B, K].
  void potential(const Mat<T>& z, const Mat<T>& rw, Mat<T>& force, Mat<T>& phi, const Mat<T>* feats = nullptr) const {
    const Mat<T> q = feats ? *feats : nn::query_features(z);
    potential_net(cfg_, plans_, z, rw, q, force, phi);
  }

  // The critic alone: v_out(v_critic_attn(...)) [B, 1] (the screened-Poisson loss's V; V2's
  // task_value and plain call).
  Mat<T> critic_value(const Mat<T>& z, const Mat<T>& rw) const {
    return cwm::critic_value(plans_, z, rw);
  }
  Mat<T> task_value(const Mat<T>& z, const Mat<T>& rw) const { return critic_value(z, rw); }
  // Phi_eff [B, 1] (V1's plain call; V2's effective_potential).
  Mat<T> effective_potential(const Mat<T>& z, const Mat<T>& rw) const {
    Mat<T> f, phi;
    potential(z, rw, f, phi);
    return phi;
  }
  // The scalar the Boltzmann logits compare: Phi_eff in V1, the task value V in V2.
  Mat<T> jump_value(const Mat<T>& z, const Mat<T>& rw) const {
    return cfg_.v2() ? task_value(z, rw) : effective_potential(z, rw);
  }
  // The plain call potential_net(z, rw): Phi_eff in V1, the task value in V2 (REFERENCE-v2.md 7.11).
  Mat<T> potential_forward(const Mat<T>& z, const Mat<T>& rw) const { return jump_value(z, rw); }
  // Whether the jump value is the step's phi (so a caller holding phi(z, rw) may pass it on).
  bool jump_value_is_phi() const { return !cfg_.v2(); }

  // force_terms(z, rw) (REFERENCE-v2.md 3): the direct heads, split into their parts.
  ForceTerms<T> force_terms(const Mat<T>& z, const Mat<T>& rw) const {
    const Index D = z.cols();
    const Mat<T> q = nn::query_features(z);
    const Mat<T> fv = nn::attend<T>(plans_.critic, z, nullptr, &rw, &q).out;
    const Mat<T> fr = nn::attend<T>(plans_.risk, z, nullptr, &rw, &q).out;
    ForceTerms<T> t;
    analytic_drive(z, t.analytic_potential, t.analytic_force);
    t.task_value = fv.rightCols(1), t.task_force_raw = fv.leftCols(D);
    t.risk_value = fr.rightCols(1), t.risk_force_raw = fr.leftCols(D);
    t.assemble(cfg_.alpha_potential, cfg_.gamma_risk);
    return t;
  }

  // U [B, 1] and alpha dU [B, D] with r = clamp(|z|, 1e-6, 1 - 1e-6) (REFERENCE.md 3).
  void analytic_drive(const Mat<T>& z, Mat<T>& U, Mat<T>& force) const {
    const Index B = z.rows(), D = z.cols();
    const Vec<T> n = geom::norms(z);
    U.resize(B, 1), force.resize(B, D);
    for (Index b = 0; b < B; ++b) {
      const T r = clamp(n(b), 1e-6, 1.0 - 1e-6);
      U(b, 0) = T(-2) * atanh_(r);
      force.row(b) = T(cfg_.alpha_potential) * (T(-2) / (r * (T(1) - r * r)) * z.row(b));
    }
  }

  // The control u [B, D] the kicks subtract: V1 CovariantControlField u(z, a, rw); V2
  // control_lift(a) (a [B, C]; the identity when C = D), which ignores z, rw and feats.
  Mat<T> control(const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw, const Mat<T>* feats = nullptr) const {
    return control_field(cfg_, plans_, z, a, rw, feats);
  }
  Mat<T> control_lift(const Mat<T>& a) const { return cwm::control_lift(cfg_, plans_, a); }

  // CovariantValueCurl F(z, a) [B, D*D] (antisymmetric, row-major per sample); zero without Boris.
  Mat<T> curl(const Mat<T>& z, const Mat<T>& a, const Mat<T>* feats = nullptr) const {
    return curl_field(cfg_, plans_, z, a, feats);
  }

  // CovariantChartTarget logits [B, K].
  Mat<T> chart_logits(const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw) const {
    return cwm::chart_logits(plans_, z, a, rw);
  }

  // CovariantMomentumInit p = lambda(z)^2 net(z).
  Mat<T> momentum_init(const Mat<T>& z) const { return cwm::momentum_init(plans_, z); }

  // Boltzmann jump logits jump_beta (V_k - V_z - d(z, c_k)) [B, K], V = jump_value: phi in V1
  // (REFERENCE.md 4, 7.4), the task value in V2 (REFERENCE-v2.md 4). `value_z` may pass
  // jump_value(z, rw) when the caller has it.
  Mat<T> boltzmann_logits(const Mat<T>& z, const Mat<T>& rw, const Mat<T>* value_z = nullptr) const {
    const Index B = z.rows(), K = cfg_.num_charts;
    const Mat<T> Vz = value_z ? *value_z : jump_value(z, rw);
    const Mat<T>& centers = w_.chart_predictor.chart_tok.chart_centers;
    Mat<T> L(B, K);
    for (Index k = 0; k < K; ++k) {
      const Mat<T> ck = centers.row(k).replicate(B, 1);
      const Vec<T> dist = geom::distance(z, ck);
      for (Index b = 0; b < B; ++b) L(b, k) = T(cfg_.jump_beta) * (center_value_(k) - Vz(b, 0) - dist(b));
    }
    return L;
  }

  // bind_chart_centers(c): project_to_ball(c) into the potential net, the chart predictor and (V1)
  // the control field.
  void bind_chart_centers(const Mat<T>& c) {
    const Mat<T> pc = geom::project_to_ball(c);
    w_.potential_net.chart_tok.chart_centers = pc;
    if (!cfg_.v2()) w_.control_net.chart_tok.chart_centers = pc;
    w_.chart_predictor.chart_tok.chart_centers = pc;
    prepare();
  }

 private:
  ModelConfig cfg_;
  WorldModelParams<T> w_;
  WorldModelPlans<T> plans_;
  Vec<T> center_value_;
};

// argmax over a row, first index on ties (torch.argmax).
template <class T>
Index row_argmax(const Mat<T>& m, Index b) {
  Index best = 0;
  for (Index k = 1; k < m.cols(); ++k)
    if (value_of(m(b, k)) > value_of(m(b, best))) best = k;
  return best;
}

template <class T>
Mat<T> softmax_rows(const Mat<T>& x) {
  Mat<T> y(x.rows(), x.cols());
  for (Index b = 0; b < x.rows(); ++b) {
    T m = x(b, 0);
    for (Index k = 1; k < x.cols(); ++k)
      if (x(b, k) > m) m = x(b, k);
    T s = T(0);
    for (Index k = 0; k < x.cols(); ++k) {
      using std::exp;
      y(b, k) = exp(x(b, k) - m);
      s += y(b, k);
    }
    y.row(b) /= s;
  }
  return y;
}

}  // namespace cwm
