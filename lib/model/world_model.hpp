// GeometricWorldModel (REFERENCE.md 3-4): the sub-modules over their attention plans, the
// Boltzmann jump logits, the conditional jump. The integration itself is the integrator
// library's (integrators/stepper.hpp); see model/rollout.hpp.
#pragma once
#include <vector>

#include "core/scalar.hpp"
#include "geometry/poincare.hpp"
#include "model/config.hpp"
#include "model/params.hpp"
#include "nn/attention.hpp"

namespace cwm {

template <class T>
class WorldModel {
 public:
  WorldModel(ModelConfig config, WorldModelParams<T> params) : cfg_(config), w_(std::move(params)) { prepare(); }

  const ModelConfig& config() const { return cfg_; }
  const WorldModelParams<T>& params() const { return w_; }
  // Mutable access for training and bind_chart_centers; call prepare() after any change.
  WorldModelParams<T>& mutable_params() { return w_; }

  // Re-forms every batch-independent product from the current weights (eval-mode spectral norms).
  void prepare() {
    const auto& pn = w_.potential_net;
    const Mat<T> pe = pn.z_embed.effective();
    const Mat<T> vf = pn.v_force_out.effective(), vo = pn.v_out.effective();
    const Mat<T> pf = pn.psi_force_out.effective(), po = pn.psi_out.effective();
    critic_ = nn::make_plan<T>(pe, pn.v_critic_attn, nullptr, &pn.chart_tok, {&vf, &vo});
    risk_ = nn::make_plan<T>(pe, pn.psi_risk_attn, nullptr, &pn.chart_tok, {&pf, &po});
    control_ = plan_of(w_.control_net);
    chart_ = plan_of(w_.chart_predictor);
    if (cfg_.use_boris) {
      const auto& c = w_.curl_net;
      const Mat<T> ze = c.z_embed.effective(), out = c.out.effective();
      curl_ = nn::make_plan<T>(ze, c.attn, &c.action_tok, nullptr, {&out});
    }
    momentum_W_ = w_.momentum_init.effective();
    // V_k = phi(c_k, one-hot_k) at the raw chart-predictor centers: batch independent.
    const Index K = cfg_.num_charts;
    const Mat<T>& centers = w_.chart_predictor.chart_tok.chart_centers;
    Mat<T> f, phi;
    potential(centers, Mat<T>(Mat<T>::Identity(K, K)), f, phi);
    center_phi_ = phi.col(0);
  }

  // CovariantPotentialNet: force [B, D] and phi [B, 1] at z with chart weights rw [B, K].
  void potential(const Mat<T>& z, const Mat<T>& rw, Mat<T>& force, Mat<T>& phi, const Mat<T>* feats = nullptr) const {
    const Index B = z.rows(), D = z.cols();
    const T a = T(cfg_.alpha_potential), gr = T(cfg_.gamma_risk);
    const Mat<T> q = feats ? *feats : nn::query_features(z);
    const Mat<T> fv = nn::attend<T>(critic_, z, nullptr, &rw, &q).out;  // [B, D + 1]
    const Mat<T> fr = nn::attend<T>(risk_, z, nullptr, &rw, &q).out;
    const Vec<T> n = geom::norms(z);
    force.resize(B, D);
    phi.resize(B, 1);
    for (Index b = 0; b < B; ++b) {
      const T r = clamp(n(b), 1e-6, 1.0 - 1e-6);
      const T U = T(-2) * atanh_(r);
      const T g = T(-2) / (r * (T(1) - r * r));  // dU = g z
      force.row(b) = a * g * z.row(b) + (T(1) - a) * fv.row(b).head(D) + gr * fr.row(b).head(D);
      phi(b, 0) = a * U + (T(1) - a) * fv(b, D) + gr * fr(b, D);
    }
  }

  // The critic alone: v_out(v_critic_attn(...)) [B, 1] (the screened-Poisson loss's V).
  Mat<T> critic_value(const Mat<T>& z, const Mat<T>& rw) const {
    return nn::attend<T>(critic_, z, nullptr, &rw).out.rightCols(1);
  }

  // CovariantControlField u(z, a, rw) [B, D].
  Mat<T> control(const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw, const Mat<T>* feats = nullptr) const {
    return nn::attend<T>(control_, z, &a, &rw, feats).out;
  }

  // CovariantValueCurl F(z, a) [B, D*D] (antisymmetric, row-major per sample); zero without Boris.
  Mat<T> curl(const Mat<T>& z, const Mat<T>& a, const Mat<T>* feats = nullptr) const {
    const Index B = z.rows(), D = z.cols();
    Mat<T> F = Mat<T>::Zero(B, D * D);
    if (!cfg_.use_boris) return F;
    const Mat<T> up = nn::attend<T>(curl_, z, &a, nullptr, feats).out;
    Index c = 0;
    for (Index i = 0; i < D; ++i)
      for (Index j = i + 1; j < D; ++j, ++c)
        for (Index b = 0; b < B; ++b) {
          F(b, i * D + j) = up(b, c);
          F(b, j * D + i) = -up(b, c);
        }
    return F;
  }

  // CovariantChartTarget logits [B, K].
  Mat<T> chart_logits(const Mat<T>& z, const Mat<T>& a, const Mat<T>& rw) const {
    return nn::attend<T>(chart_, z, &a, &rw).out;
  }

  // CovariantMomentumInit p = lambda(z)^2 net(z).
  Mat<T> momentum_init(const Mat<T>& z) const {
    const Vec<T> l = geom::conformal_factor(z);
    return geom::scale_rows(Vec<T>(l.array() * l.array()), Mat<T>(z * momentum_W_.transpose()));
  }

  // Boltzmann jump logits jump_beta (V_k - V_z - d(z, c_k)) [B, K], V = phi (REFERENCE.md 4, 7.4).
  // `phi_z` may pass phi(z, rw) when the caller has it.
  Mat<T> boltzmann_logits(const Mat<T>& z, const Mat<T>& rw, const Mat<T>* phi_z = nullptr) const {
    const Index B = z.rows(), K = cfg_.num_charts;
    Mat<T> Vz;
    if (phi_z) {
      Vz = *phi_z;
    } else {
      Mat<T> f;
      potential(z, rw, f, Vz);
    }
    const Mat<T>& centers = w_.chart_predictor.chart_tok.chart_centers;
    Mat<T> L(B, K);
    for (Index k = 0; k < K; ++k) {
      const Mat<T> ck = centers.row(k).replicate(B, 1);
      const Vec<T> dist = geom::distance(z, ck);
      for (Index b = 0; b < B; ++b) L(b, k) = T(cfg_.jump_beta) * (center_phi_(k) - Vz(b, 0) - dist(b));
    }
    return L;
  }

  // bind_chart_centers(c): project_to_ball(c) into the potential net, control field and chart predictor.
  void bind_chart_centers(const Mat<T>& c) {
    const Mat<T> pc = geom::project_to_ball(c);
    w_.potential_net.chart_tok.chart_centers = pc;
    w_.control_net.chart_tok.chart_centers = pc;
    w_.chart_predictor.chart_tok.chart_centers = pc;
    prepare();
  }

 private:
  nn::AttentionPlan<T> plan_of(const ControlFieldParams<T>& m) const {
    const Mat<T> ze = m.z_embed.effective(), out = m.out.effective();
    return nn::make_plan<T>(ze, m.attn, &m.action_tok, &m.chart_tok, {&out});
  }

  ModelConfig cfg_;
  WorldModelParams<T> w_;
  nn::AttentionPlan<T> critic_, risk_, control_, chart_, curl_;
  Mat<T> momentum_W_;
  Vec<T> center_phi_;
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
