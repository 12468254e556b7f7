// check_rollout (check_rollout.hpp): the oracle's rollout in double and in cwm's own float path,
// whole or restarted step by step from the other side's states, compared with the other side's
// outputs under tolerances measured from the float path.
#include "check/check_rollout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "check/substep_trace.hpp"
#include "model/model_io.hpp"
#include "model/rollout.hpp"

namespace cwm::check {

OtherDType parse_other_dtype(const std::string& s) {
  if (s == "float32") return OtherDType::Float32;
  if (s == "float64") return OtherDType::Float64;
  throw InputError("--dtype: unknown dtype \"" + s + "\" (float32 or float64)");
}

const char* other_dtype_name(OtherDType d) { return d == OtherDType::Float32 ? "float32" : "float64"; }

const io::Tensor* find_other(const io::File& f, const std::string& name) {
  if (f.has("output." + name)) return &f.at("output." + name);
  if (f.has(name)) return &f.at(name);
  return nullptr;
}

namespace {

constexpr double kEps32 = std::numeric_limits<float>::epsilon();
constexpr double kEps64 = std::numeric_limits<double>::epsilon();

// The tensors that have one entry per horizon step ([B, H, ...]), in the order a step computes
// them, with the operation that computes them; every other output is compared as a whole.
struct StepTensor {
  const char* name;
  int order;
  const char* operation;
};
constexpr StepTensor kStepTensors[] = {
    {"chart_logits", 0, "chart predictor (chart_logits)"},
    {"jumped", 1, "jump decision"},
    {"z_trajectory", 2, "the integrator's sub-steps (z)"},
    {"momenta", 2, "the integrator's sub-steps (p)"},
    {"phi_eff", 3, "potential (phi_eff)"},
    {"hodge_conservative_ratio", 4, "Hodge diagnostic"},
    {"hodge_solenoidal_ratio", 4, "Hodge diagnostic"},
    {"hodge_harmonic_ratio", 4, "Hodge diagnostic"},
    {"hodge_harmonic_forces", 4, "Hodge diagnostic"},
};
const StepTensor* step_tensor(const std::string& name) {
  for (const StepTensor& s : kStepTensors)
    if (name == s.name) return &s;
  return nullptr;
}

// The other side's state to restart from before horizon step t (step-wise mode): its z, p after
// step t-1 and its router weights (softmax of its chart logits at t-1 when jumps are on).
struct OtherStates {
  Mat<double> z, p, logits;  // [B, H*D], [B, H*D], [B, H*K]
};

template <class T>
std::unique_ptr<NoiseSource<T>> step_noise(const RolloutInputs& in, Index t, Index per_step) {
  if (!in.noise) return std::make_unique<ZeroNoise<T>>();
  const auto first = in.noise->begin() + t * per_step;
  return std::make_unique<TensorNoise<T>>(std::vector<double>(first, first + per_step), in.B,
                                          static_cast<Index>(in.z0.cols()));
}

// The state before horizon step t, as the oracle restarts it (step-wise) or as its own rollout
// had it (whole): t = 0 is the inputs' for both.
struct StepStart {
  Mat<double> z, p, rw;
};
StepStart restart_state(const WorldModel<double>& m, const RolloutInputs& in, const OtherStates& s, Index t) {
  const ModelConfig& c = m.config();
  const Index D = c.latent_dim, K = c.num_charts;
  if (t == 0) return {in.z0, m.momentum_init(in.z0), in.rw0};
  StepStart st{s.z.middleCols((t - 1) * D, D), s.p.middleCols((t - 1) * D, D), in.rw0};
  if (c.use_jump) st.rw = softmax_rows(Mat<double>(s.logits.middleCols((t - 1) * K, K)));
  return st;
}

// The oracle's rollout at scalar T: whole, or each step restarted from the other side's state;
// with `trace`, its state after every sub-step is recorded there.
template <class T>
RolloutOutput<double> oracle(const WorldModel<T>& m, const WorldModel<double>& md, const RolloutInputs& in,
                             const OtherStates* restart, SubStepTrace* trace = nullptr) {
  const ModelConfig& c = m.config();
  const Index B = in.B, H = in.H, D = c.latent_dim, K = c.num_charts, A = c.action_width(), N = c.n_refine_steps;
  // One step from (z, p, rw): recorded into `trace` from horizon step t's first sub-step, or not.
  const auto run = [&](Index t, const Mat<T>& z, const Mat<T>& p, const Mat<T>& a, const Mat<T>& rw, NoiseSource<T>& noise) {
    if (!trace) return widen(rollout_from(m, z, p, a, rw, noise));
    TraceRecorder<T> recorder(*trace);
    recorder.seek(t);
    return widen(rollout_from(m, z, p, a, rw, noise, seed_scheme(), std::nullopt, recorder));
  };
  if (!restart) {
    auto noise = in.noise ? std::unique_ptr<NoiseSource<T>>(std::make_unique<TensorNoise<T>>(*in.noise, B, D))
                          : std::unique_ptr<NoiseSource<T>>(std::make_unique<ZeroNoise<T>>());
    const Mat<T> z0 = cast<T>(in.z0);
    return run(0, z0, m.momentum_init(z0), cast<T>(in.actions), cast<T>(in.rw0), *noise);
  }
  RolloutOutput<double> o;
  o.B = B, o.H = H;
  o.z_trajectory.resize(B, H * D), o.momenta.resize(B, H * D), o.chart_logits.resize(B, H * K);
  o.jumped.assign(B * H, 0);
  o.phi_eff.resize(B, H), o.hodge_harmonic_forces.resize(B, H * D);
  o.hodge_conservative_ratio.resize(B, H), o.hodge_solenoidal_ratio.resize(B, H), o.hodge_harmonic_ratio.resize(B, H);
  o.energy.resize(B, H * N);
  double var_sum = 0;
  for (Index t = 0; t < H; ++t) {
    const StepStart st = restart_state(md, in, *restart, t);
    auto noise = step_noise<T>(in, t, N * B * D);
    // At t = 0 the momentum is the model's own momentum_init at this scalar, as in a whole rollout.
    const Mat<T> p0 = t == 0 ? m.momentum_init(cast<T>(st.z)) : cast<T>(st.p);
    const RolloutOutput<double> s = run(t, cast<T>(st.z), p0, cast<T>(Mat<double>(in.actions.middleCols(t * A, A))), cast<T>(st.rw), *noise);
    o.z_trajectory.middleCols(t * D, D) = s.z_trajectory, o.momenta.middleCols(t * D, D) = s.momenta;
    o.chart_logits.middleCols(t * K, K) = s.chart_logits;
    for (Index b = 0; b < B; ++b) o.jumped[b * H + t] = s.jumped[b];
    o.phi_eff.col(t) = s.phi_eff.col(0);
    o.hodge_conservative_ratio.col(t) = s.hodge_conservative_ratio.col(0);
    o.hodge_solenoidal_ratio.col(t) = s.hodge_solenoidal_ratio.col(0);
    o.hodge_harmonic_ratio.col(t) = s.hodge_harmonic_ratio.col(0);
    o.hodge_harmonic_forces.middleCols(t * D, D) = s.hodge_harmonic_forces;
    o.energy.middleCols(t * N, N) = s.energy;
    o.router_weights_final = s.router_weights_final;
    var_sum += s.energy_var;  // each step's mean over b of the unbiased variance over its N sub-steps
  }
  o.energy_var = var_sum / double(H);
  return o;
}

double top_two_gap(const Mat<double>& m, Index b) {
  double first = -std::numeric_limits<double>::infinity(), second = first;
  for (Index k = 0; k < m.cols(); ++k) {
    const double v = m(b, k);
    if (v > first) second = first, first = v;
    else if (v > second) second = v;
  }
  return first - second;
}

std::string at_string(Index b, Index t, Index i, bool per_step) {
  std::ostringstream s;
  s << "b=" << b;
  if (per_step) s << " t=" << t;
  s << " i=" << i;
  return s.str();
}

}  // namespace

CheckReport check_rollout(const WorldModel<double>& m, const RolloutInputs& in, const io::File& other,
                          const CheckOptions& o) {
  const ModelConfig& c = m.config();
  const Index B = in.B, H = in.H, D = c.latent_dim, K = c.num_charts;
  if (!in.noise && c.T_c > 0)
    throw InputError("the inputs carry no input.noise but the model's thermostat draws (T_c = " + std::to_string(c.T_c) +
                     "): another implementation's draws cannot be reproduced; inject them as input.noise [H, N, B, D]");
  CheckReport r;
  r.options = o, r.B = B, r.H = H;

  // The other side's states, read first: the step-wise oracle restarts from them.
  OtherStates states;
  const auto per_step_matrix = [&](const std::string& name, Index width) -> std::optional<Mat<double>> {
    const io::Tensor* t = find_other(other, name);
    if (!t) return std::nullopt;
    return io::as_matrix(*t, name, {B, H, width});
  };
  const auto z_other = per_step_matrix("z_trajectory", D), p_other = per_step_matrix("momenta", D);
  const auto logits_other = per_step_matrix("chart_logits", K);
  if (!z_other || !p_other) throw InputError("the outputs need at least z_trajectory and momenta (as output.* or bare names)");
  if (o.stepwise && c.use_jump && !logits_other)
    throw InputError("--stepwise with jumps on needs the other side's chart_logits (its router weights are their softmax)");
  states.z = *z_other, states.p = *p_other;
  if (logits_other) states.logits = *logits_other;
  for (Index i = 0; i < states.z.size(); ++i)
    if (!std::isfinite(states.z.data()[i]) || !std::isfinite(states.p.data()[i]))
      throw InputError("the other side's z_trajectory or momenta hold NaN or Inf (element " + std::to_string(i) + ")");
  if (o.stepwise)
    for (Index b = 0; b < B; ++b)
      for (Index t = 0; t < H; ++t)
        if (!(states.z.block(b, t * D, 1, D).norm() < 1.0))
          throw InputError("the other side's z_trajectory leaves the ball at b=" + std::to_string(b) + " t=" + std::to_string(t) +
                           ": step-wise mode cannot restart from it");

  // The other side's sub-step traces, when it gives them: the oracle then records its own.
  const Index S = c.n_refine_steps * static_cast<Index>(seed_scheme().steps.size());
  const std::optional<SubStepTrace> trace_other = read_other_trace(other, H, S, B, D);
  std::optional<SubStepTrace> trace_ref, trace_flt;
  if (trace_other) trace_ref.emplace(H, S, B, D), trace_flt.emplace(H, S, B, D);

  const OtherStates* restart = o.stepwise ? &states : nullptr;
  const RolloutOutput<double> ref = oracle(m, m, in, restart, trace_ref ? &*trace_ref : nullptr);
  const WorldModel<float> mf(c, cast_params<float>(m.params(), c));
  const RolloutOutput<double> flt = oracle(mf, m, in, restart, trace_flt ? &*trace_flt : nullptr);
  const io::File ref_file = rollout_outputs(ref, c), flt_file = rollout_outputs(flt, c);

  // excluded(b, t): the element no longer describes the same path, after a jump flip within
  // rounding (whole mode: that step and every later one of the sample; step-wise: that step).
  // The float path's own flips are left out of its error measurement in the same way.
  std::vector<uint8_t> excluded(B * H, 0), float_excluded(B * H, 0);
  const auto mark = [&](std::vector<uint8_t>& ex, Index b, Index t) {
    for (Index u = t; u < (o.stepwise ? t + 1 : H); ++u) ex[b * H + u] = 1;
  };
  for (Index b = 0; b < B; ++b)
    for (Index t = 0; t < H; ++t)
      if (flt.jumped[b * H + t] != ref.jumped[b * H + t]) mark(float_excluded, b, t);

  // Scaled errors |x - y| / max(1, |y|) of the float path per (tensor, step), times the slack,
  // plus the floor: the float32 tolerances (per step for the per-step tensors, one otherwise).
  const auto scaled = [](double x, double y) { return std::abs(x - y) / std::max(1.0, std::abs(y)); };
  std::map<std::string, std::vector<double>> float_tolerances;
  for (const auto& [name, tr] : ref_file.tensors) {
    const std::vector<double> vr = tr.to_doubles(), vf = flt_file.at(name).to_doubles();
    std::vector<double>& tol = float_tolerances[name];
    if (step_tensor(name)) {
      const Index W = static_cast<Index>(vr.size()) / (B * H);
      tol.assign(H, 0.0);
      for (Index b = 0; b < B; ++b)
        for (Index t = 0; t < H; ++t) {
          if (float_excluded[b * H + t]) continue;
          for (Index i = 0; i < W; ++i)
            tol[t] = std::max(tol[t], scaled(vf[(b * H + t) * W + i], vr[(b * H + t) * W + i]));
        }
    } else {
      const Index W = tr.shape.size() == 2 ? tr.shape[1] : static_cast<Index>(vr.size());
      tol.assign(1, 0.0);
      for (size_t i = 0; i < vr.size(); ++i)
        if (!(tr.shape.size() == 2 && float_excluded[(static_cast<Index>(i) / W) * H + H - 1]))
          tol[0] = std::max(tol[0], scaled(vf[i], vr[i]));
    }
    for (double& x : tol) x = kFloatSlack * x + kFloorEps * kEps32;
  }
  const auto tolerance = [&](const std::string& name, Index t) {
    if (o.dtype == OtherDType::Float64) return kFloat64Tolerance;
    const std::vector<double>& tol = float_tolerances.at(name);
    return tol.size() == 1 ? tol[0] : tol[static_cast<size_t>(t)];
  };

  // Jump decisions that differ: within rounding of the Boltzmann threshold or not.
  const io::Tensor* jumped_other_t = find_other(other, "jumped");
  std::vector<double> jumped_other;
  if (jumped_other_t) {
    if (jumped_other_t->shape != std::vector<int64_t>{B, H})
      throw InputError("jumped has shape " + io::shape_string(jumped_other_t->shape) + ", the oracle's is " +
                       io::shape_string({B, H}));
    jumped_other = jumped_other_t->to_doubles();
    const OtherStates own{ref.z_trajectory, ref.momenta, ref.chart_logits};
    for (Index t = 0; t < H; ++t)
      for (Index b = 0; b < B; ++b) {
        const bool mine = ref.jumped[b * H + t] != 0, theirs = jumped_other[b * H + t] != 0;
        if (mine == theirs || excluded[b * H + t]) continue;
        const StepStart st = restart_state(m, in, o.stepwise ? states : own, t);
        const Mat<double> zb = st.z.row(b), rwb = st.rw.row(b);
        const Mat<double> L = m.boltzmann_logits(zb, rwb);
        JumpFlip f;
        f.b = b, f.t = t, f.other_jumped = theirs;
        f.logit_gap = top_two_gap(L, 0), f.weight_gap = top_two_gap(rwb, 0);
        const double Lmax = std::max(1.0, L.cwiseAbs().maxCoeff());
        if (o.dtype == OtherDType::Float64) {
          f.logit_rounding = kFloat64Tolerance * Lmax;
          f.weight_rounding = t == 0 ? kEps64 : kFloat64Tolerance * std::max(1.0, std::abs(ref.chart_logits.middleCols((t - 1) * K, K).row(b).maxCoeff()));
        } else {
          const Mat<float> Lf = mf.boltzmann_logits(cast<float>(zb), cast<float>(rwb));
          f.logit_rounding = kFloatSlack * (cast<double>(Lf) - L).cwiseAbs().maxCoeff() + kFloorEps * kEps32 * Lmax;
          // The router weights are the softmax of the chart logits of step t-1 (Lipschitz 1), so
          // their rounding is at most the chart logits' tolerance there.
          f.weight_rounding = t == 0 ? kEps32
                                     : tolerance("chart_logits", t - 1) *
                                           std::max(1.0, ref.chart_logits.middleCols((t - 1) * K, K).row(b).cwiseAbs().maxCoeff());
        }
        f.within_rounding = f.logit_gap <= f.logit_rounding || f.weight_gap <= f.weight_rounding;
        if (f.within_rounding) mark(excluded, b, t);
        r.flips.push_back(f);
      }
  }
  const bool any_flip = std::any_of(r.flips.begin(), r.flips.end(), [](const JumpFlip& f) { return f.within_rounding; });

  // Every tensor the oracle writes, in its file's (alphabetical) order.
  const double eps = o.dtype == OtherDType::Float32 ? kEps32 : kEps64;
  int best_order = 1 << 20;
  for (const auto& [name, tr] : ref_file.tensors) {
    TensorRow row;
    row.name = name, row.shape = tr.shape;
    const io::Tensor* to = find_other(other, name);
    if (!to) {
      row.provided = false;
      r.rows.push_back(row);
      continue;
    }
    if (to->shape != tr.shape)
      throw InputError(name + " has shape " + io::shape_string(to->shape) + ", the oracle's is " + io::shape_string(tr.shape));
    const std::vector<double> vr = tr.to_doubles(), vo = to->to_doubles();
    const StepTensor* st = step_tensor(name);
    const Index W = st ? static_cast<Index>(vr.size()) / (B * H) : 0;
    double worst_ratio = -1;
    for (size_t i = 0; i < vr.size(); ++i) {
      Index b = 0, t = 0, j = static_cast<Index>(i);
      if (st) b = static_cast<Index>(i) / (H * W), t = (static_cast<Index>(i) / W) % H, j = static_cast<Index>(i) % W;
      else if (tr.shape.size() == 2) b = static_cast<Index>(i) / tr.shape[1], j = static_cast<Index>(i) % tr.shape[1];
      const bool skip = st ? excluded[b * H + t] != 0 : (name == "energy_var" ? any_flip : (tr.shape.size() == 2 && excluded[b * H + H - 1]));
      if (skip) {
        ++row.excluded;
        continue;
      }
      ++row.compared;
      double tol, err;
      if (name == "jumped") {  // decisions: compared exactly; flips within rounding were excluded above
        err = vo[i] != vr[i] ? 1.0 : 0.0;
        tol = 0.5;
      } else {
        if (!std::isfinite(vo[i])) err = std::numeric_limits<double>::infinity();
        else err = scaled(vo[i], vr[i]);
        tol = tolerance(name, t);
        row.max_abs = std::max(row.max_abs, std::abs(vo[i] - vr[i]));
        row.max_scaled = std::max(row.max_scaled, err);
      }
      const double ratio = err / tol;
      if (ratio > worst_ratio) worst_ratio = ratio, row.worst_at = at_string(b, t, j, st != nullptr), row.tolerance = tol;
      if (err > tol || std::isnan(err)) {
        ++row.failing;
        if (st && (row.first_failing_step < 0 || t < row.first_failing_step))
          row.first_failing_step = static_cast<int>(t), row.first_failing_at = at_string(b, t, j, true);
        else if (!st && row.first_failing_at.empty()) row.first_failing_at = at_string(b, t, j, false);
      }
    }
    if (worst_ratio <= 0) row.worst_at = "-";  // identical everywhere: no worst element
    row.eps_units = row.max_scaled / eps;
    row.pass = row.failing == 0;
    if (!row.pass) {
      r.pass = false;
      // The earliest failing step; within it, the earliest operation of the step.
      const Index t = st ? row.first_failing_step : H;  // whole-rollout tensors rank after every step
      const int order = st ? st->order : 5;
      if (!r.first || t < r.first->t || (t == r.first->t && order < best_order)) {
        r.first = Departure{t, st ? st->operation : (name == "energy_var" ? "sub-step energies (energy_var)" : name.c_str()), name,
                            row.first_failing_at};
        best_order = order;
      }
    }
    r.rows.push_back(row);
  }

  // The traces name the sub-step: of the earliest step where they fail, unless an operation that
  // comes before the integrator in that step (chart predictor, jump) fails there already.
  if (trace_other) {
    TraceComparison tc = compare_traces(*trace_ref, *trace_flt, *trace_other, o.dtype, excluded, float_excluded);
    for (TensorRow& row : tc.rows) {
      r.pass = r.pass && row.pass;
      r.rows.push_back(std::move(row));
    }
    const int integrator_order = step_tensor("z_trajectory")->order;
    if (tc.first && (!r.first || tc.first->t < r.first->t || (tc.first->t == r.first->t && best_order >= integrator_order))) {
      const Scheme scheme = seed_scheme();
      r.first = Departure{tc.first->t, "the integrator's " + substep_name(scheme, c.n_refine_steps, tc.first->s), tc.first->tensor,
                          tc.first->at, static_cast<int>(tc.first->s), scheme.steps[size_t(tc.first->s) % scheme.steps.size()].op};
    }
  }
  return r;
}

std::string format_report(const CheckReport& r) {
  std::ostringstream s;
  const bool f32 = r.options.dtype == OtherDType::Float32;
  s << "cwm check: " << other_dtype_name(r.options.dtype) << " outputs, B=" << r.B << " H=" << r.H << ", "
    << (r.options.stepwise ? "step-wise (each horizon step restarted from the other side's z, p and router weights)"
                           : "whole rollout")
    << "\ntolerance: scaled error |d| / max(1, |oracle|) <= "
    << (f32 ? "10 x cwm's own float path error at that tensor and step + 8 float32 eps" : "1e-10 (the golden agreement)") << "\n";
  char line[512];
  std::snprintf(line, sizeof line, "%-26s %-12s %11s %11s %11s %11s  %-16s %s\n", "tensor", "shape", "max|d|", "scaled",
                f32 ? "eps32" : "eps64", "tolerance", "worst at", "verdict");
  s << line;
  for (const TensorRow& row : r.rows) {
    if (!row.provided) {
      std::snprintf(line, sizeof line, "%-26s %-12s %11s %11s %11s %11s  %-16s %s\n", row.name.c_str(),
                    io::shape_string(row.shape).c_str(), "-", "-", "-", "-", "-", "not provided");
      s << line;
      continue;
    }
    std::string verdict = row.pass ? "ok" : "FAIL (" + std::to_string(row.failing) + " of " + std::to_string(row.compared) + ")";
    if (row.excluded) verdict += ", " + std::to_string(row.excluded) + " after a rounding flip left out";
    std::snprintf(line, sizeof line, "%-26s %-12s %11.3e %11.3e %11.3g %11.3e  %-16s %s\n", row.name.c_str(),
                  io::shape_string(row.shape).c_str(), row.max_abs, row.max_scaled, row.eps_units, row.tolerance,
                  row.worst_at.c_str(), verdict.c_str());
    s << line;
  }
  for (const JumpFlip& f : r.flips) {
    std::snprintf(line, sizeof line,
                  "jump decision b=%lld t=%lld differs (other side %s): Boltzmann top-two gap %.3e (rounding %.3e), "
                  "router-weight gap %.3e (rounding %.3e): %s\n",
                  static_cast<long long>(f.b), static_cast<long long>(f.t), f.other_jumped ? "jumped" : "stayed", f.logit_gap,
                  f.logit_rounding, f.weight_gap, f.weight_rounding,
                  f.within_rounding ? "a flip within rounding of the threshold, not a failure" : "FAIL: not within rounding");
    s << line;
  }
  if (r.first) {
    if (r.first->t < r.H)
      s << "first departure: horizon step " << r.first->t << ", " << r.first->operation << " (" << r.first->tensor << " at "
        << r.first->at << ")\n";
    else
      s << "first departure: " << r.first->operation << " (" << r.first->tensor << " at " << r.first->at
        << "; every per-step output agrees)\n";
  }
  int failing = 0, compared = 0;
  for (const TensorRow& row : r.rows) failing += !row.pass, compared += row.provided;
  s << "verdict: " << (r.pass ? "AGREE" : "DISAGREE") << " (" << compared << " tensors compared, " << failing << " failing)\n";
  return s.str();
}

}  // namespace cwm::check
