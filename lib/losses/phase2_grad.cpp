// phase2_loss_and_grad: the taped rollout, the loss terms on its outputs, and the reverse pass.
#include "grad/rollout_tape.hpp"
#include "grad/spectral_training.hpp"
#include "losses/phase2.hpp"
#include "losses/phase2_parts.hpp"

namespace cwm {

LossResult phase2_loss_and_grad(const WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, RotationVariant rotation) {
  const ModelConfig& c = m.config();
  validate_phase2_batch(batch, c);
  const Index D = c.latent_dim, K = c.num_charts, N = c.n_refine_steps, B = batch.B();
  const grad::ModelPlans P = grad::form_plans(c, m.params());
  const grad::StepConstants k = grad::step_constants(phase2_step_params(m, rotation));
  const grad::RolloutTape tape = grad::rollout_forward(m, P, batch.z0, batch.actions, batch.rw0, noise, k);
  const RolloutOutput<double>& o = tape.out;

  LossResult L;
  phase2::rollout_terms(o, batch, D, K, L);
  // Screened Poisson through the same plans, keeping the critic's evaluation on the stencil.
  const phase2::PoissonStencil ps = phase2::poisson_stencil(o, batch, c, noise);
  grad::FieldEval critic;
  const Mat<double> V_all = grad::critic_forward(P, ps.stencil, ps.rw_rep, &critic);
  Vec<double> dV_all;
  L.terms["screened_poisson"] = phase2::screened_poisson_term(ps, Vec<double>(V_all.col(0)), cfg, grad ? &dV_all : nullptr);
  const double curl_count = phase2::curl_size_count(o, N);
  phase2::add_total(cfg, cfg.w_curl_size > 0 ? grad::curl_size_sum(tape, k) : 0.0, curl_count, L);
  if (!grad) return L;

  *grad = Gradients(c, m.params());
  grad::PlanGrads pg(P);
  grad::RolloutSeeds seeds = phase2::rollout_term_seeds(o, batch, cfg, D, K, N, curl_count);
  {  // screened Poisson: the points are constants, the weights (and rw*) carry the gradient
    Mat<double> drw_rep = Mat<double>::Zero(ps.rw_rep.rows(), K);
    grad::critic_backward(P, critic, ps.rw_rep, Mat<double>(dV_all), pg, phase2::kPoissonRouterWeightsCarryGradient ? &drw_rep : nullptr);
    if (phase2::kPoissonRouterWeightsCarryGradient)
      seeds.drouter_weights_final = poisson_router_weights_vjp(drw_rep, ps.sample.index, B, o.H, c.version);
  }
  grad::rollout_backward(P, k, tape, seeds, pg);
  grad::plans_backward(P, pg, *grad);
  return L;
}

LossResult phase2_loss_and_grad(WorldModel<double>& m, const Phase2Batch& batch, const LossConfig& cfg,
                                NoiseSource<double>& noise, Gradients* grad, SpectralMode mode, RotationVariant rotation) {
  LossResult r = phase2_loss_and_grad(static_cast<const WorldModel<double>&>(m), batch, cfg, noise, grad, rotation);
  if (mode == SpectralMode::Train) spectral_write_back(m);
  return r;
}

}  // namespace cwm
