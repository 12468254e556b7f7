// prepare_simulation / run_simulation (simulate.hpp): the logic of `cwm simulate`, moved here
// from lib/cli/cmd_simulate.cpp so that the Python module runs the very same code.
#include "runs/simulate.hpp"

#include <cmath>
#include <stdexcept>

#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm {

InitialState read_initial_state(const io::File& f, const std::string& what) {
  for (const char* name : {"z", "p"}) {
    const io::Tensor& t = f.at(name);
    if (t.shape.size() != 2)
      throw InputError(what + ": tensor '" + name + "' has shape " + io::shape_string(t.shape) + ", expected [B, D]");
  }
  InitialState s;
  s.z = io::as_matrix(f.at("z"), "z", f.at("z").shape);
  s.p = io::as_matrix(f.at("p"), "p", f.at("z").shape);
  if (s.z.rows() < 1 || s.z.cols() < 1) throw InputError(what + ": the state is empty");
  if (!s.z.allFinite() || !s.p.allFinite()) throw InputError(what + ": z or p is not finite");
  return s;
}

void check_inside_ball(const Mat<double>& z, const std::string& what) {
  for (Index b = 0; b < z.rows(); ++b) {
    const double r = z.row(b).norm();
    if (!(r < 1.0))
      throw InputError(what + ": particle " + std::to_string(b) + " is outside the ball (|z| = " + std::to_string(r) + ")");
  }
}

namespace {

void validate(const SimulateOptions& o) {
  if (!(o.dt > 0) || !std::isfinite(o.dt)) throw InputError("--dt must be positive and finite, got " + std::to_string(o.dt));
  if (o.steps < 1) throw InputError("--steps must be >= 1, got " + std::to_string(o.steps));
  if (o.burn_in < 0 || o.burn_in >= o.steps)
    throw InputError("--burn-in must be in [0, steps), got " + std::to_string(o.burn_in) + " with --steps " +
                     std::to_string(o.steps));
  if (!(o.gamma >= 0) || !std::isfinite(o.gamma)) throw InputError("--gamma must be >= 0, got " + std::to_string(o.gamma));
  if (!(o.temperature >= 0) || !std::isfinite(o.temperature))
    throw InputError("--temperature must be >= 0, got " + std::to_string(o.temperature));
  if (!std::isfinite(o.beta_curl)) throw InputError("--beta-curl must be finite");
  if (!(o.min_length >= 0) || !std::isfinite(o.min_length))
    throw InputError("--min-length must be >= 0, got " + std::to_string(o.min_length));
  if (o.dim < 0) throw InputError("--dim must be >= 1, got " + std::to_string(o.dim));
  if (o.init.empty() && o.particles < 1) throw InputError("--particles must be >= 1 (or pass --init FILE)");
}

io::Tensor vector_tensor(const Vec<double>& v) { return io::from_matrix(Mat<double>(v.transpose()), {int64_t(v.size())}); }

}  // namespace

Simulation prepare_simulation(SimulateOptions o) {
  validate(o);
  Simulation s;
  s.resolved = resolve_scheme(o.scheme);
  SchemeVariants& v = s.variants;
  v = s.resolved.variants;
  if (!o.rotation.empty()) v.rotation = parse_rotation_variant(o.rotation);
  if (!o.drift.empty()) v.drift = parse_drift_variant(o.drift);
  if (!o.kick.empty()) v.kick = parse_kick_variant(o.kick);
  if (!o.factors.empty()) v.factors = parse_metric_factors(o.factors);
  s.metric = parse_metric_name(o.metric);

  if (!o.init.empty()) {
    const InitialState in = read_initial_state(o.init_tensors ? *o.init_tensors : io::read(o.init), o.init);
    if (o.particles > 0 && o.particles != in.z.rows())
      throw InputError("--particles " + std::to_string(o.particles) + " but " + o.init + " holds " +
                       std::to_string(in.z.rows()) + " particles");
    if (o.dim > 0 && o.dim != in.z.cols())
      throw InputError("--dim " + std::to_string(o.dim) + " but " + o.init + " has dimension " + std::to_string(in.z.cols()));
    if (s.metric == Metric::Poincare) check_inside_ball(in.z, o.init);
    s.z = in.z, s.p = in.p;
  }
  fields::install_world_model_field<double>(o.weights, o.reference_version);
  int D = o.dim;
  if (!o.init.empty()) D = int(s.z.cols());
  if (D == 0 && !o.weights.empty() && fields::spec_uses_world_model(o.field)) D = fields::world_model_latent_dim(o.weights);
  if (D == 0) D = 16;
  s.field = fields::make_field<double>(o.field, D);

  StepParams& par = s.params;
  apply_variants(par, v);
  par.metric = s.metric;
  par.h = o.dt, par.gamma = o.gamma, par.T_c = o.temperature, par.beta_curl = o.beta_curl;
  const CflBounds cfl = cfl_bounds(o.min_length, o.dt, o.gamma, o.temperature, D);
  par.F_max = cfl.F_max, par.V_alg = cfl.V_alg, par.cf_max = cfl.cf_max;

  // Draw 0 of the seed's stream is the initial momenta; the thermostat uses draws 1, 2, ...
  const NoiseStream stream = parse_noise_stream(o.noise);
  if (o.init.empty()) {
    s.z = Mat<double>::Zero(o.particles, D);
    s.p.resize(o.particles, D);
    make_noise<double>(stream, o.seed, 0)->normal(s.p);
    // The thermal law of p at z is N(0, T lambda(z)^2 I) (the O step's stationary law).
    const Vec<double> lambda = conformal_factor(s.z, par.geometry());
    for (Index b = 0; b < s.p.rows(); ++b) s.p.row(b) *= std::sqrt(o.temperature) * lambda(b);
  }

  const LetterTotals totals = letter_totals(s.resolved.scheme);
  if (!s.resolved.is_preset && !inconsistent_letters(totals).empty())
    s.note = "the letter totals of scheme '" + o.scheme + "' are " + format_totals(totals) + " (not 1 for " +
             inconsistent_letters(totals) + ")";
  s.options = std::move(o);
  return s;
}

io::File run_simulation(Simulation& s) {
  const SimulateOptions& o = s.options;
  Mat<double> z = s.z, p = s.p;
  const Index D = z.cols();
  const std::unique_ptr<NoiseSource<double>> noise = make_noise<double>(parse_noise_stream(o.noise), o.seed, 1);
  Stepper<double> stepper(s.resolved.scheme, s.params);
  Vec<double> sum_z2 = Vec<double>::Zero(D), sum_p2 = Vec<double>::Zero(D);
  integrate(stepper, z, p, *s.field, *noise, o.steps, [&](const StepState<double>& st) {
    if (st.step > o.burn_in) {
      sum_z2 += st.z.array().square().colwise().sum().matrix().transpose();
      sum_p2 += st.p.array().square().colwise().sum().matrix().transpose();
    }
    if ((st.step % 64 == 0 || st.step == o.steps) && !(st.z.allFinite() && st.p.allFinite()))
      throw std::runtime_error("the integration diverged (non-finite state) by step " + std::to_string(st.step) +
                               "; try a smaller --dt");
  }, Phi::Skip);
  const double n = double(o.steps - o.burn_in) * double(z.rows());

  io::File out;
  out.tensors["z"] = io::from_matrix(z, {z.rows(), z.cols()});
  out.tensors["p"] = io::from_matrix(p, {p.rows(), p.cols()});
  out.tensors["mean_z2"] = vector_tensor(sum_z2 / n);
  out.tensors["mean_p2"] = vector_tensor(sum_p2 / n);
  const SchemeVariants& v = s.variants;
  auto& md = out.metadata;
  md["scheme"] = s.resolved.scheme.name;
  md["scheme_text"] = scheme_text(s.resolved.scheme);
  md["letter_totals"] = format_totals(letter_totals(s.resolved.scheme));
  md["rotation"] = to_string(v.rotation);
  md["drift"] = to_string(v.drift);
  md["kick"] = to_string(v.kick);
  md["metric"] = to_string(s.metric);
  md["metric_factors"] = to_string(v.factors);
  md["field"] = s.field->name();
  if (fields::spec_uses_world_model(o.field)) md["weights"] = o.weights;
  md["dt"] = std::to_string(o.dt);
  md["steps"] = std::to_string(o.steps);
  md["burn_in"] = std::to_string(o.burn_in);
  md["particles"] = std::to_string(z.rows());
  md["gamma"] = std::to_string(o.gamma);
  md["temperature"] = std::to_string(o.temperature);
  md["beta_curl"] = std::to_string(o.beta_curl);
  md["min_length"] = std::to_string(o.min_length);
  md["seed"] = std::to_string(o.seed);
  md["noise"] = o.noise;
  md["init"] = !o.init.empty() ? o.init : "origin, thermal momenta (" + o.noise + " draw 0)";
  md["force_evaluations"] = std::to_string(stepper.force_evaluations());
  md["curl_evaluations"] = std::to_string(stepper.curl_evaluations());
  return out;
}

}  // namespace cwm
