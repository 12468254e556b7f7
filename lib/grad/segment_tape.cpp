#include "grad/segment_tape.hpp"

#include "geometry/poincare_backward.hpp"
#include "loss_terms/curl_size.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/drift_backward.hpp"
#include "integrators/substeps/kick.hpp"
#include "integrators/substeps/risk_metric.hpp"
#include "integrators/substeps/risk_metric_backward.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/rotation_backward.hpp"
#include "integrators/substeps/thermostat.hpp"
#include "integrators/substeps/thermostat_backward.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm::grad {

const std::vector<RotationVariant>& trainable_rotation_variants() {
  static const std::vector<RotationVariant> v = {RotationVariant::BorisReference, RotationVariant::Cayley, RotationVariant::Exp};
  return v;
}

namespace {
std::string trainable_rotation_list() {
  std::string s;
  for (RotationVariant v : trainable_rotation_variants()) s += (s.empty() ? "" : ", ") + to_string(v);
  return s;
}
bool is_trainable_rotation(RotationVariant r) {
  for (RotationVariant v : trainable_rotation_variants())
    if (v == r) return true;
  return false;
}
}  // namespace

RotationVariant parse_trainable_rotation(const std::string& name) {
  for (RotationVariant v : trainable_rotation_variants())
    if (to_string(v) == name) return v;
  throw InputError("rotation variant '" + name + "' cannot be trained (trainable: " + trainable_rotation_list() + ")");
}

StepConstants step_constants(const StepParams& p) {
  if (p.drift != DriftVariant::Seed || p.metric != Metric::Poincare)
    throw InputError("gradients are implemented for the reference step only (seed drift, Poincare metric)");
  if (!is_trainable_rotation(p.rotation))
    throw InputError("gradients are implemented for the rotations " + trainable_rotation_list() + " only, not '" +
                     to_string(p.rotation) + "'");
  StepConstants k;
  k.h = p.h, k.F_max = p.F_max, k.V_alg = p.V_alg, k.cf_max = p.cf_max, k.beta = p.beta_curl;
  k.rotation = p.rotation_on;
  k.rotation_variant = p.rotation;
  k.risk_alpha = p.risk_metric_alpha;
  k.ou = ou_coefficients(p.gamma, p.h, p.T_c);  // the O sub-step spans the whole step
  if (p.c2_override) k.ou.c2 = *p.c2_override;
  return k;
}

// The seed scheme "B/2 R B/2 A/2 O A/2 B/2", as Stepper runs it.
Segment segment_forward(const ModelPlans& P, const StepConstants& k, const M& z0, const M& p0, const M& a, const M& rw,
                        int n, NoiseSource<double>& noise) {
  Segment seg;
  seg.a = a, seg.rw = rw;
  seg.evals.resize(size_t(n) + 1);
  seg.steps.resize(size_t(n));
  seg.p.reserve(size_t(n) + 1);
  field_forward(P, z0, a, rw, k.F_max, seg.evals[0]);
  seg.p.push_back(p0);
  RecordingNoise rec(noise);
  const double half = 0.5 * k.h;
  for (int s = 0; s < n; ++s) {
    const FieldEval& e0 = seg.evals[size_t(s)];
    StepRecord& st = seg.steps[size_t(s)];
    st.pm = seg.p.back();
    kick(st.pm, e0.kick, half);
    st.pr = st.pm;
    if (k.rotation) {
      curl_forward(P, e0, a, st.curl);
      // The reference's variant as a constant in the only rotate() here, as before the variants
      // were trainable, so the reference's training stays bit for bit (rotate_trainable.cpp).
      if (k.rotation_variant == RotationVariant::BorisReference)
        rotate(st.pr, e0.z, st.curl.F, k.h, k.beta, RotationVariant::BorisReference, Metric::Poincare);
      else
        rotate_trainable(st.pr, e0.z, st.curl.F, k.h, k.beta, k.rotation_variant);
    }
    const M f_sol = (st.pr - st.pm) / std::max(k.h, 1e-8);
    st.hodge = hodge_decompose<double>(M(e0.force + f_sol), e0.force, f_sol);
    if (k.risk_alpha > 0) {  // from the unsquashed force and the rotation's curl at z_s, as Stepper
      st.risk = risk_tensor(e0.z, e0.force, k.rotation ? &st.curl.F : nullptr, Metric::Poincare);
      st.scale = risk_scale(st.risk, k.risk_alpha);
    }
    const V* scale = k.risk_alpha > 0 ? &st.scale : nullptr;
    st.p1 = st.pr;
    kick(st.p1, e0.kick, half);
    st.za = e0.z;
    drift_seed(st.za, st.p1, half, k.V_alg, Metric::Poincare, scale);
    st.p2 = st.p1;
    M xi_scratch;
    thermostat(st.p2, st.za, k.ou, k.cf_max, Metric::Poincare, rec, xi_scratch, scale);
    st.xi = rec.last;
    M z = st.za;
    drift_seed(z, st.p2, half, k.V_alg, Metric::Poincare, scale);
    field_forward(P, z, a, rw, k.F_max, seg.evals[size_t(s) + 1]);
    M p = st.p2;
    kick(p, seg.evals[size_t(s) + 1].kick, half);
    seg.p.push_back(std::move(p));
  }
  return seg;
}

namespace {
void add_if(M& acc, const M& x) {
  if (x.size()) acc += x;
}
}  // namespace

void segment_backward(const ModelPlans& P, const StepConstants& k, const Segment& seg, const SegmentSeeds& seeds,
                      PlanGrads& pg, M& dz0, M& dp0, M* drw) {
  const size_t n = seg.n();
  const Index B = seg.z(0).rows(), D = seg.z(0).cols();
  const double half = 0.5 * k.h, hsol = std::max(k.h, 1e-8);
  std::vector<FieldSeeds> fs(n + 1);
  for (size_t s = 0; s <= n; ++s) {
    fs[s].zero(B, D);
    add_if(fs[s].dphi, seeds.dphi[s]);
  }
  M dz = M::Zero(B, D), dp = M::Zero(B, D);
  add_if(dz, seeds.dz[n]);
  add_if(dp, seeds.dp[n]);
  for (size_t s = n; s-- > 0;) {
    const StepRecord& st = seg.steps[s];
    const FieldEval& e0 = seg.evals[s];
    // p_{s+1} = p2 - h/2 kick(z_{s+1})
    M dp2 = dp;
    fs[s + 1].dkick -= half * dp;
    // the field at z_{s+1} has all its cotangents now (this step's last kick, the next step's kicks, phi)
    field_backward(P, seg.evals[s + 1], seg.a, seg.rw, k.F_max, fs[s + 1], pg, dz, drw);
    // z_{s+1} = drift(za, p2)
    const bool risk = k.risk_alpha > 0;
    const V* scale = risk ? &st.scale : nullptr;
    V ds = V::Zero(risk ? B : 0);
    V* dscale = risk ? &ds : nullptr;
    M dza = M::Zero(B, D);
    drift_seed_backward(st.za, st.p2, half, k.V_alg, dz, dza, dp2, scale, dscale);
    // p2 = c1 p1 + c2 c(za) xi
    M dp1 = M::Zero(B, D);
    thermostat_backward(st.za, st.xi, k.ou, k.cf_max, dp2, dp1, dza, scale, dscale);
    // za = drift(z_s, p1)
    M dzs = M::Zero(B, D);
    drift_seed_backward(e0.z, st.p1, half, k.V_alg, dza, dzs, dp1, scale, dscale);
    // s = 1 + alpha ||T(force(z_s), F(z_s), z_s)||
    M dF = M::Zero(B, k.rotation ? D * D : 0);
    if (risk) risk_scale_backward(e0.z, e0.force, k.rotation ? &st.curl.F : nullptr, st.risk, k.risk_alpha, ds, fs[s].dforce,
                                  k.rotation ? &dF : nullptr, dzs);
    // p1 = pr - h/2 kick(z_s)
    M dpr = dp1;
    fs[s].dkick -= half * dp1;
    M dpm = M::Zero(B, D);
    // Hodge: harmonic = (force + f_sol) - force - f_sol. The two paths cancel exactly, as in autograd.
    if (seeds.dharmonic[s].size()) {
      const M& gh = seeds.dharmonic[s];
      const M dtotal = gh, dcons = -gh, dsol = -gh;
      fs[s].dforce += dtotal + dcons;
      const M dfsol = dtotal + dsol;
      dpr += dfsol / hsol;
      dpm -= dfsol / hsol;
    }
    if (k.rotation) {
      rotation_backward(e0.z, st.curl.F, st.pm, k.h, k.beta, k.rotation_variant, dpr, dpm, dzs, dF);
      if (seeds.dcurl_size != 0) loss::curl_size_backward(e0.z, st.curl.F, k.h, k.beta, seeds.dcurl_size, dF, dzs);
      curl_backward(P, e0, seg.a, st.curl, dF, pg, dzs);
    } else {
      dpm += dpr;
    }
    // pm = p_s - h/2 kick(z_s)
    fs[s].dkick -= half * dpm;
    dp = dpm;
    add_if(dp, seeds.dp[s]);
    dz = dzs;
    add_if(dz, seeds.dz[s]);
  }
  field_backward(P, seg.evals[0], seg.a, seg.rw, k.F_max, fs[0], pg, dz, drw);
  dz0 = std::move(dz);
  dp0 = std::move(dp);
}

}  // namespace cwm::grad
