// The measurements of `cwm compare` (scheme_comparison.hpp), each the studies' own function.
#include "common/scheme_comparison.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/codec.hpp"
#include "common/distributed_for.hpp"
#include "common/flat_oscillator.hpp"
#include "common/start_states.hpp"
#include "common/strong_error.hpp"
#include "integrators/fields/analytic.hpp"

namespace cwm {
// The fields that travel between MPI ranks (distributed_for): everything a comparison holds.
CWM_CODEC_FIELDS_OF(Scheme, s, s.name, s.steps)
}  // namespace cwm

namespace cwm::study {

CWM_CODEC_FIELDS_OF(ComparedScheme, c, c.label, c.scheme, c.variants)
CWM_CODEC_FIELDS_OF(StrongResult, s, s.system, s.h, s.error, s.halving, s.cpu_seconds, s.steps, s.field_evals,
                    s.floor, s.fit, s.window_h_min, s.window_h_max, s.constant, s.verdict, s.consistent)
CWM_CODEC_FIELDS_OF(SamplingResult, s, s.x2_bias, s.kinetic_T, s.config_T, s.x2_exact, s.stable, s.verdict)
CWM_CODEC_FIELDS_OF(StabilityScan, s, s.largest_stable, s.first_unstable, s.tried, s.stable, s.method)
CWM_CODEC_FIELDS_OF(SchemeComparison, c, c.scheme, c.strong, c.energy, c.energy_verdict, c.sampling, c.stability,
                    c.stability_verdict, c.force_evals_per_step, c.curl_evals_per_step, c.cpu_ns_per_particle_step)

namespace ref = cwm::reference;

nlohmann::json CompareSettings::json() const {
  return {{"model", ref::to_string(model)},
          {"gamma", gamma},
          {"beta_curl", beta_curl},
          {"batch", batch},
          {"r_min", r_min},
          {"r_max", r_max},
          {"speed", speed},
          {"t_end", t_end},
          {"k_min", k_min},
          {"k_max", k_max},
          {"rtol", rtol},
          {"atol", atol},
          {"reference_solver", "cvode-adams"},
          {"check_solver", "arkode-erk"},
          {"fit_h_max", fit_h_max},
          {"fit_floor_factor", fit_floor_factor},
          {"energy_h", energy_h},
          {"energy_steps", energy_steps},
          {"per_decade", per_decade},
          {"fit_decades", fit_decades},
          {"h", h},
          {"omega", omega},
          {"kT", kT},
          {"sampling_gamma", sampling_gamma},
          {"replicas", replicas},
          {"sampling_batch", sampling_batch},
          {"burn", burn},
          {"steps", steps},
          {"stab_h_min", stab_h_min},
          {"stab_h_max", stab_h_max},
          {"stab_t", stab_t},
          {"bisections", bisections}};
}

namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();

// Order against the continuous model; verdict "inconsistent" when the error does not fall at the
// finest halving in the window (order <= 1/2, the convergence study's test for "no limit").
StrongResult strong_order(const ComparedScheme& cs, const Field<double>& field, const CompareSettings& c,
                          const Start& start, HalvingRuns& runs) {
  const bool frictionless = letter_totals(cs.scheme).of('O') == 0;
  const ContinuousSystem sys{ref::to_string(c.model) + (frictionless ? "-frictionless" : ""), c.model, 1.0,
                             frictionless};
  const StrongReference r = solve_strong_reference(field, sys, c.gamma, c.beta_curl, start, c.t_end, c.rtol, c.atol);
  runs = run_halvings(cs.scheme, cs.variants, field, c.gamma, c.beta_curl, start, c.t_end, c.k_min, c.k_max);
  StrongResult s;
  s.system = sys.name;
  s.floor = r.floor;
  for (std::size_t j = 0; j < runs.z.size(); ++j) {
    s.h.push_back(std::ldexp(1.0, -(c.k_min + int(j))));
    const double e = strong_error(runs.z[j], r.z);
    s.error.push_back(std::isfinite(e) ? e : std::numeric_limits<double>::infinity());
    s.steps.push_back(runs.steps[j]);
    s.field_evals.push_back(runs.force_evals[j] + runs.curl_evals[j]);
    s.cpu_seconds.push_back(runs.cpu_seconds[j]);
  }
  s.halving = halving_orders(s.error);
  const double floor = std::max(r.floor, 1e-15) * c.fit_floor_factor;
  // The order over the settled window (fit.hpp), as the convergence study reports it: the finest
  // halvings that agree within 0.1, not a slope through pre-asymptotic ones.
  const SettledOrder so = settled_order(s.h, s.error, c.fit_h_max, floor, kSettleTolerance);
  s.fit = LineFit{so.order, so.order_se, so.points};
  s.window_h_min = so.h_min, s.window_h_max = so.h_max;
  s.constant = kNan;
  if (so.reported()) {
    double m = 0;
    std::size_t n = 0;
    for (std::size_t j = 0; j < s.h.size(); ++j)
      if (s.h[j] >= so.h_min * (1 - 1e-12) && s.h[j] <= so.h_max * (1 + 1e-12) && s.error[j] > floor &&
          std::isfinite(s.error[j]))
        m += std::log2(s.error[j]) - so.order * std::log2(s.h[j]), ++n;
    s.constant = std::exp2(m / double(n));
  }
  const bool all_bad = std::none_of(s.error.begin(), s.error.end(), [](double e) { return std::isfinite(e); });
  const std::string window = "(h <= " + fields::format_param(c.fit_h_max) + ", error > " + format_significant(floor, 2) + ")";
  if (all_bad) {
    s.verdict = "diverged at every h tried";
  } else if (so.status == OrderStatus::TooFewPoints) {
    s.verdict = "no order: " + std::to_string(so.points) + " errors in the window " + window;
  } else if (so.status == OrderStatus::Unsettled) {
    s.verdict = "no order: the finest halving orders disagree " + window;
  } else if (so.status == OrderStatus::NotConverging) {
    double finest = kNan;
    for (std::size_t j = 0; j < s.h.size(); ++j)
      if (s.h[j] <= c.fit_h_max * (1 + 1e-12) && s.error[j] > floor && std::isfinite(s.error[j])) finest = s.halving[j];
    s.verdict = "inconsistent: error does not fall (finest halving " + format_significant(finest, 2) + ")";
  } else {
    s.consistent = true;
    s.verdict = "order " + format_with_error(s.fit.slope, s.fit.slope_se);
  }
  return s;
}

// Replicas of the flat oscillator at h, every replica seeded on its own: the same noise for every
// scheme (common random numbers), so the schemes' differences are not sampling noise.
SamplingResult sampling_at_h(const ComparedScheme& cs, const CompareSettings& c, std::uint64_t seed) {
  StepParams par;
  par.h = c.h, par.gamma = c.sampling_gamma, par.T_c = c.kT, par.metric = Metric::Flat;
  apply_variants(par, cs.variants);
  SamplingResult s;
  s.x2_exact = c.kT / (c.omega * c.omega);
  std::vector<double> bias, kin, conf;
  s.stable = true;
  for (int r = 0; r < c.replicas; ++r) {
    const FlatMoments m =
        flat_oscillator_moments(cs.scheme, par, c.omega, c.kT, c.sampling_batch, c.burn, c.steps, derive_seed(seed, r));
    // A diverging run overflows its averages; one well beyond any stationary value is no sample either.
    if (!std::isfinite(m.x2) || !std::isfinite(m.p2) || m.x2 > 1e6 * s.x2_exact) s.stable = false;
    bias.push_back(m.x2 - s.x2_exact), kin.push_back(m.p2), conf.push_back(m.grad2 / m.lap);
  }
  if (!s.stable) {
    s.x2_bias = s.kinetic_T = s.config_T = MeanInterval{kNan, kNan, kNan, kNan, std::size_t(c.replicas)};
    s.verdict = "unstable at h = " + fields::format_param(c.h);
    return s;
  }
  s.x2_bias = replica_interval(bias), s.kinetic_T = replica_interval(kin), s.config_T = replica_interval(conf);
  s.verdict = "bias <x^2> " + format_with_error(s.x2_bias.mean, s.x2_bias.se);
  return s;
}

std::string stability_verdict(const StabilityScan& st, const CompareSettings& c) {
  if (std::isnan(st.largest_stable)) return "unstable at every h tried (h >= " + fields::format_param(c.stab_h_min) + ")";
  if (std::isinf(st.first_unstable)) return "stable at every h tried (h <= " + format_significant(st.largest_stable, 3) + ")";
  return "largest stable h " + format_significant(st.largest_stable, 3) + " (unstable at " +
         format_significant(st.first_unstable, 3) + ")";
}

}  // namespace

std::vector<SchemeComparison> compare_schemes(const std::vector<ComparedScheme>& schemes, const Field<double>& field,
                                              const CompareSettings& c, std::uint64_t seed, int threads) {
  // One set of start states for every scheme and measurement (stream 0); sampling replicas
  // draw from stream 1.
  const Start start = make_start(c.batch, field.dim(), c.r_min, c.r_max, c.speed, derive_seed(seed, 0));
  const std::uint64_t sampling_seed = derive_seed(seed, 1);
  std::vector<SchemeComparison> out(schemes.size());
  // One scheme an item, over MPI ranks and threads; every rank ends with all of them.
  distributed_for(schemes.size(), threads, [&](std::size_t i) {
    const ComparedScheme& cs = schemes[i];
    SchemeComparison& r = out[i];
    r.scheme = cs;
    HalvingRuns runs;
    r.strong = strong_order(cs, field, c, start, runs);
    // Cost: evaluations per step as the difference of the two finest runs, which leaves out the
    // first step's evaluation at the start state (the cache has nothing yet); CPU over the three
    // finest runs.
    const std::size_t last = runs.steps.size() - 1;
    const double extra_steps = double(runs.steps[last] - runs.steps[last - 1]);
    r.force_evals_per_step = double(runs.force_evals[last] - runs.force_evals[last - 1]) / extra_steps;
    r.curl_evals_per_step = double(runs.curl_evals[last] - runs.curl_evals[last - 1]) / extra_steps;
    double cpu = 0, particle_steps = 0;
    for (std::size_t j = runs.steps.size() >= 3 ? runs.steps.size() - 3 : 0; j < runs.steps.size(); ++j)
      cpu += runs.cpu_seconds[j], particle_steps += double(runs.steps[j]) * double(c.batch);
    r.cpu_ns_per_particle_step = 1e9 * cpu / particle_steps;

    StepParams ep;
    ep.h = c.energy_h, ep.gamma = 0.0, ep.T_c = 0.0, ep.beta_curl = c.beta_curl;
    apply_variants(ep, cs.variants);
    Stepper<double> stepper(cs.scheme, ep);
    r.energy = energy_trace(stepper, field, start, c.energy_h, c.energy_steps, c.per_decade, c.fit_decades);
    if (!std::isfinite(r.energy.envelope_final))
      r.energy_verdict = "diverged within " + std::to_string(c.energy_steps) + " steps at h = " +
                         fields::format_param(c.energy_h);
    else
      r.energy_verdict = "envelope " + format_significant(r.energy.envelope_final, 2) + ", growth " +
                         format_with_error(r.energy.growth, r.energy.growth_se);

    r.sampling = sampling_at_h(cs, c, sampling_seed);
    r.stability = scan_stability(cs.scheme, cs.variants, field, c.beta_curl, start, c.stab_h_min, c.stab_h_max,
                                 c.bisections, c.stab_t);
    r.stability_verdict = stability_verdict(r.stability, c);
  }, [&](std::size_t i) { return std::tie(out[i]); });
  return out;
}

}  // namespace cwm::study
