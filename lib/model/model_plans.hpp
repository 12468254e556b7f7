// The world model's batch-independent products, formed once per weight update from the
// parameters (eval-mode spectral norms): the five attention plans (nn/attention.hpp) and the
// effective momentum-init and control-lift weights. This is the one place they are formed:
// WorldModel<T>::prepare() calls form_world_model_plans without tapes; the gradient tape
// (grad::form_plans) calls it with WorldModelPlanTapes, which keep each spectral norm's power-iteration
// vectors for the reverse pass (model_plans_backward.hpp).
//
// HeadTape and head_forward: one attention head evaluated through its plan, with what its reverse
// pass needs kept when a tape is given (nullptr: no tape, as nn::attend's basis_scores).
#pragma once
#include "model/config.hpp"
#include "model/params.hpp"
#include "nn/attention.hpp"
#include "nn/spectral_linear_backward.hpp"

namespace cwm {

template <class T>
struct WorldModelPlans {
  nn::AttentionPlan<T> critic, risk;  // the potential net's two heads
  nn::AttentionPlan<T> control;       // V1's control field
  nn::AttentionPlan<T> chart;         // the chart predictor
  nn::AttentionPlan<T> curl;          // with Boris only
  Mat<T> momentum_W;                  // [D, D] effective momentum-init weight
  Mat<T> lift_W;                      // [D, C] effective control-lift weight (V2 with lift weights)
};

// The spectral-norm tapes of every effective weight the plans were formed from.
template <class T>
struct WorldModelPlanTapes {
  nn::SpectralTape<T> p_z, v_force, v_out, psi_force, psi_out;  // potential net
  nn::SpectralTape<T> c_z, c_out;                               // control field (V1)
  nn::SpectralTape<T> k_z, k_out;                               // chart predictor
  nn::SpectralTape<T> u_z, u_out;                               // curl (Boris)
  nn::SpectralTape<T> momentum, lift;                           // lift: V2 with lift weights
};

namespace detail {
// The effective weight; with a tape, through spectral_forward (whose W_eff is effective() bit for bit).
template <class T>
Mat<T> effective_weight(const nn::SpectralLinear<T>& s, nn::SpectralTape<T>* tape) {
  if (!tape) return s.effective();
  *tape = nn::spectral_forward(s);
  return tape->W_eff;
}

// A control-field-shaped module (control net, chart predictor): z-embedding, attention with action
// and chart context, one output head.
template <class T>
nn::AttentionPlan<T> control_like_plan(const ControlFieldParams<T>& m, nn::SpectralTape<T>* tz, nn::SpectralTape<T>* to) {
  const Mat<T> ze = effective_weight(m.z_embed, tz), out = effective_weight(m.out, to);
  return nn::make_plan<T>(ze, m.attn, &m.action_tok, &m.chart_tok, {&out});
}
}  // namespace detail

template <class T>
WorldModelPlans<T> form_world_model_plans(const ModelConfig& c, const WorldModelParams<T>& w, WorldModelPlanTapes<T>* t = nullptr) {
  WorldModelPlans<T> P;
  const auto& pn = w.potential_net;
  const Mat<T> pe = detail::effective_weight(pn.z_embed, t ? &t->p_z : nullptr);
  const Mat<T> vf = detail::effective_weight(pn.v_force_out, t ? &t->v_force : nullptr);
  const Mat<T> vo = detail::effective_weight(pn.v_out, t ? &t->v_out : nullptr);
  const Mat<T> pf = detail::effective_weight(pn.psi_force_out, t ? &t->psi_force : nullptr);
  const Mat<T> po = detail::effective_weight(pn.psi_out, t ? &t->psi_out : nullptr);
  P.critic = nn::make_plan<T>(pe, pn.v_critic_attn, nullptr, &pn.chart_tok, {&vf, &vo});
  P.risk = nn::make_plan<T>(pe, pn.psi_risk_attn, nullptr, &pn.chart_tok, {&pf, &po});
  if (!c.v2()) P.control = detail::control_like_plan(w.control_net, t ? &t->c_z : nullptr, t ? &t->c_out : nullptr);
  if (has_lift_weights(c)) P.lift_W = detail::effective_weight(w.control_lift, t ? &t->lift : nullptr);
  P.chart = detail::control_like_plan(w.chart_predictor, t ? &t->k_z : nullptr, t ? &t->k_out : nullptr);
  if (c.use_boris) {
    const auto& cu = w.curl_net;
    const Mat<T> ze = detail::effective_weight(cu.z_embed, t ? &t->u_z : nullptr);
    const Mat<T> out = detail::effective_weight(cu.out, t ? &t->u_out : nullptr);
    P.curl = nn::make_plan<T>(ze, cu.attn, &cu.action_tok, nullptr, {&out});
  }
  P.momentum_W = detail::effective_weight(w.momentum_init, t ? &t->momentum : nullptr);
  return P;
}

// One attend() call and, with a tape, its result and basis scores for attend_backward.
template <class T>
struct HeadTape {
  nn::AttentionResult<T> att;
  Mat<T> G;
};

// The head's output [B, out]; `a`, `rw` as nn::attend; `feats` = query_features(z) or null.
template <class T>
Mat<T> head_forward(const nn::AttentionPlan<T>& plan, const Mat<T>& z, const Mat<T>* a, const Mat<T>* rw,
                    const Mat<T>* feats, HeadTape<T>* tape) {
  if (!tape) return nn::attend<T>(plan, z, a, rw, feats).out;
  tape->att = nn::attend<T>(plan, z, a, rw, feats, &tape->G);
  return tape->att.out;
}

}  // namespace cwm
