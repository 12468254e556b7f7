// Reverse mode of form_world_model_plans (model_plans.hpp): the cotangents of the plan tensors,
// accumulated over every evaluation of a loss (WorldModelPlanGrads), carried to the weights once
// (matrix-product chain rule through make_plan, spectral norms differentiated through sigma with
// u, v constant: nn/spectral_linear_backward.hpp).
#pragma once
#include "model/model_plans.hpp"
#include "nn/attention_backward.hpp"

namespace cwm {

template <class T>
struct WorldModelPlanGrads {
  nn::AttentionPlanGrad<T> critic, risk, control, chart, curl;
  Mat<T> dmomentum_eff;   // [D, D] cotangent of the effective momentum-init weight
  Mat<T> dchart_centers;  // [K, D] direct cotangent of chart_predictor's raw centers (the jump target)
  Mat<T> dlift_eff;       // [D, C] cotangent of the effective control-lift weight (V2)
  WorldModelPlanGrads(const WorldModelPlans<T>& P, const WorldModelParams<T>& w)
      : critic(P.critic), risk(P.risk), control(P.control), chart(P.chart), curl(P.curl),
        dmomentum_eff(Mat<T>::Zero(P.momentum_W.rows(), P.momentum_W.cols())),
        dchart_centers(Mat<T>::Zero(w.chart_predictor.chart_tok.chart_centers.rows(),
                                    w.chart_predictor.chart_tok.chart_centers.cols())),
        dlift_eff(Mat<T>::Zero(P.lift_W.rows(), P.lift_W.cols())) {}
};

namespace detail {
template <class T>
Mat<T> zeros_like(const Mat<T>& m) {
  return Mat<T>::Zero(m.rows(), m.cols());
}

// control_like_plan's reverse pass: plan cotangents -> the module's weight gradients g.
template <class T>
void control_like_plan_backward(const ControlFieldParams<T>& m, const nn::SpectralTape<T>& tz,
                                const nn::SpectralTape<T>& to, const nn::AttentionPlan<T>& plan,
                                const nn::AttentionPlanGrad<T>& pg, ControlFieldParams<T>& g) {
  Mat<T> dze = zeros_like(tz.W_eff), dout = zeros_like(to.W_eff);
  nn::make_plan_backward<T>(tz.W_eff, m.attn, &m.action_tok, &m.chart_tok, {&to.W_eff}, plan, pg,
                            {&dze, &g.attn, &g.action_tok, &g.chart_tok, {&dout}});
  nn::spectral_backward(m.z_embed, tz, dze, g.z_embed.weight);
  nn::spectral_backward(m.out, to, dout, g.out.weight);
}
}  // namespace detail

// Adds the weight gradients implied by the plan cotangents `pg` to `g` (the parameters' layout).
template <class T>
void form_world_model_plans_backward(const ModelConfig& c, const WorldModelParams<T>& w, const WorldModelPlans<T>& P,
                               const WorldModelPlanTapes<T>& t, const WorldModelPlanGrads<T>& pg, WorldModelParams<T>& g) {
  using detail::zeros_like;
  {
    const auto& pn = w.potential_net;
    auto& gp = g.potential_net;
    Mat<T> dze = zeros_like(t.p_z.W_eff), dvf = zeros_like(t.v_force.W_eff), dvo = zeros_like(t.v_out.W_eff);
    Mat<T> dpf = zeros_like(t.psi_force.W_eff), dpo = zeros_like(t.psi_out.W_eff);
    nn::make_plan_backward<T>(t.p_z.W_eff, pn.v_critic_attn, nullptr, &pn.chart_tok, {&t.v_force.W_eff, &t.v_out.W_eff},
                              P.critic, pg.critic, {&dze, &gp.v_critic_attn, nullptr, &gp.chart_tok, {&dvf, &dvo}});
    nn::make_plan_backward<T>(t.p_z.W_eff, pn.psi_risk_attn, nullptr, &pn.chart_tok, {&t.psi_force.W_eff, &t.psi_out.W_eff},
                              P.risk, pg.risk, {&dze, &gp.psi_risk_attn, nullptr, &gp.chart_tok, {&dpf, &dpo}});
    nn::spectral_backward(pn.z_embed, t.p_z, dze, gp.z_embed.weight);
    nn::spectral_backward(pn.v_force_out, t.v_force, dvf, gp.v_force_out.weight);
    nn::spectral_backward(pn.v_out, t.v_out, dvo, gp.v_out.weight);
    nn::spectral_backward(pn.psi_force_out, t.psi_force, dpf, gp.psi_force_out.weight);
    nn::spectral_backward(pn.psi_out, t.psi_out, dpo, gp.psi_out.weight);
  }
  if (!c.v2()) detail::control_like_plan_backward(w.control_net, t.c_z, t.c_out, P.control, pg.control, g.control_net);
  if (has_lift_weights(c)) nn::spectral_backward(w.control_lift, t.lift, pg.dlift_eff, g.control_lift.weight);
  detail::control_like_plan_backward(w.chart_predictor, t.k_z, t.k_out, P.chart, pg.chart, g.chart_predictor);
  g.chart_predictor.chart_tok.chart_centers += pg.dchart_centers;
  if (c.use_boris) {
    const auto& cu = w.curl_net;
    auto& gc = g.curl_net;
    Mat<T> dze = zeros_like(t.u_z.W_eff), dout = zeros_like(t.u_out.W_eff);
    nn::make_plan_backward<T>(t.u_z.W_eff, cu.attn, &cu.action_tok, nullptr, {&t.u_out.W_eff}, P.curl, pg.curl,
                              {&dze, &gc.attn, &gc.action_tok, nullptr, {&dout}});
    nn::spectral_backward(cu.z_embed, t.u_z, dze, gc.z_embed.weight);
    nn::spectral_backward(cu.out, t.u_out, dout, gc.out.weight);
  }
  nn::spectral_backward(w.momentum_init, t.momentum, pg.dmomentum_eff, g.momentum_init.weight);
}

}  // namespace cwm
