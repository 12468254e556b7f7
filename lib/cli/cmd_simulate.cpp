// cwm simulate: runs a splitting scheme with chosen sub-step variants on a field and writes the
// final state and the time- and ensemble-averaged second moments (safetensors).
#include <cmath>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/schemes/integrate.hpp"
#include "integrators/schemes/presets.hpp"
#include "integrators/substeps/variant_names.hpp"
#include "io/safetensors.hpp"

namespace cwm::cli {

namespace {

struct SimulateOptions {
  std::string scheme, rotation, drift, kick, metric = "poincare", factors, field, weights, init, out, noise = "philox";
  std::string reference_version;
  int dim = 0;
  double dt = 0, gamma = 1.0, temperature = 0.1, beta_curl = 1.0, min_length = 0.0;
  long steps = 0, particles = 0, burn_in = 0;
  uint64_t seed = 0;
};

// z and p [B, D] of an --init file.
void read_state(const std::string& path, Mat<double>& z, Mat<double>& p) {
  const io::File f = io::read(path);
  for (const char* name : {"z", "p"}) {
    const io::Tensor& t = f.at(name);
    if (t.shape.size() != 2)
      throw InputError(path + ": tensor '" + name + "' has shape " + io::shape_string(t.shape) + ", expected [B, D]");
  }
  z = io::as_matrix(f.at("z"), "z", f.at("z").shape);
  p = io::as_matrix(f.at("p"), "p", f.at("z").shape);
  if (z.rows() < 1 || z.cols() < 1) throw InputError(path + ": the state is empty");
  if (!z.allFinite() || !p.allFinite()) throw InputError(path + ": z or p is not finite");
}

void check_inside_ball(const Mat<double>& z, const std::string& what) {
  for (Index b = 0; b < z.rows(); ++b) {
    const double r = z.row(b).norm();
    if (!(r < 1.0))
      throw InputError(what + ": particle " + std::to_string(b) + " is outside the ball (|z| = " + std::to_string(r) + ")");
  }
}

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

io::Tensor vector_tensor(const Vec<double>& v) {
  return io::from_matrix(Mat<double>(v.transpose()), {int64_t(v.size())});
}

int run_simulate(const SimulateOptions& o) {
  validate(o);
  ResolvedScheme r = resolve_scheme(o.scheme);
  SchemeVariants v = r.variants;
  if (!o.rotation.empty()) v.rotation = parse_rotation_variant(o.rotation);
  if (!o.drift.empty()) v.drift = parse_drift_variant(o.drift);
  if (!o.kick.empty()) v.kick = parse_kick_variant(o.kick);
  if (!o.factors.empty()) v.factors = parse_metric_factors(o.factors);
  const Metric metric = parse_metric_name(o.metric);

  Mat<double> z, p;
  if (!o.init.empty()) {
    read_state(o.init, z, p);
    if (o.particles > 0 && o.particles != z.rows())
      throw InputError("--particles " + std::to_string(o.particles) + " but " + o.init + " holds " +
                       std::to_string(z.rows()) + " particles");
    if (o.dim > 0 && o.dim != z.cols())
      throw InputError("--dim " + std::to_string(o.dim) + " but " + o.init + " has dimension " + std::to_string(z.cols()));
    if (metric == Metric::Poincare) check_inside_ball(z, o.init);
  }
  fields::install_world_model_field<double>(o.weights, o.reference_version);
  int D = o.dim;
  if (!o.init.empty()) D = int(z.cols());
  if (D == 0 && !o.weights.empty() && fields::spec_uses_world_model(o.field)) D = fields::world_model_latent_dim(o.weights);
  if (D == 0) D = 16;
  const auto field = fields::make_field<double>(o.field, D);

  StepParams par;
  apply_variants(par, v);
  par.metric = metric;
  par.h = o.dt, par.gamma = o.gamma, par.T_c = o.temperature, par.beta_curl = o.beta_curl;
  const CflBounds cfl = cfl_bounds(o.min_length, o.dt, o.gamma, o.temperature, D);
  par.F_max = cfl.F_max, par.V_alg = cfl.V_alg, par.cf_max = cfl.cf_max;

  // Draw 0 of the seed's stream is the initial momenta; the thermostat uses draws 1, 2, ...
  const NoiseStream stream = parse_noise_stream(o.noise);
  const std::unique_ptr<NoiseSource<double>> noise_source = make_noise<double>(stream, o.seed, 1);
  NoiseSource<double>& noise = *noise_source;
  if (o.init.empty()) {
    z = Mat<double>::Zero(o.particles, D);
    p.resize(o.particles, D);
    make_noise<double>(stream, o.seed, 0)->normal(p);
    // The thermal law of p at z is N(0, T lambda(z)^2 I) (the O step's stationary law).
    const Vec<double> lambda = conformal_factor(z, par.geometry());
    for (Index b = 0; b < p.rows(); ++b) p.row(b) *= std::sqrt(o.temperature) * lambda(b);
  }

  const LetterTotals totals = letter_totals(r.scheme);
  if (!r.is_preset && !inconsistent_letters(totals).empty())
    std::cerr << "cwm: note: the letter totals of scheme '" << o.scheme << "' are " << format_totals(totals)
              << " (not 1 for " << inconsistent_letters(totals) << ")\n";

  Stepper<double> stepper(r.scheme, par);
  Vec<double> sum_z2 = Vec<double>::Zero(D), sum_p2 = Vec<double>::Zero(D);
  integrate(stepper, z, p, *field, noise, o.steps, [&](const StepState<double>& s) {
    if (s.step > o.burn_in) {
      sum_z2 += s.z.array().square().colwise().sum().matrix().transpose();
      sum_p2 += s.p.array().square().colwise().sum().matrix().transpose();
    }
    if ((s.step % 64 == 0 || s.step == o.steps) && !(s.z.allFinite() && s.p.allFinite()))
      throw std::runtime_error("the integration diverged (non-finite state) by step " + std::to_string(s.step) +
                               "; try a smaller --dt");
  }, Phi::Skip);
  const double n = double(o.steps - o.burn_in) * double(z.rows());

  io::File out;
  out.tensors["z"] = io::from_matrix(z, {z.rows(), z.cols()});
  out.tensors["p"] = io::from_matrix(p, {p.rows(), p.cols()});
  out.tensors["mean_z2"] = vector_tensor(sum_z2 / n);
  out.tensors["mean_p2"] = vector_tensor(sum_p2 / n);
  auto& md = out.metadata;
  md["scheme"] = r.scheme.name;
  md["scheme_text"] = scheme_text(r.scheme);
  md["letter_totals"] = format_totals(totals);
  md["rotation"] = to_string(v.rotation);
  md["drift"] = to_string(v.drift);
  md["kick"] = to_string(v.kick);
  md["metric"] = to_string(metric);
  md["metric_factors"] = to_string(v.factors);
  md["field"] = field->name();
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
  md["init"] = o.init.empty() ? "origin, thermal momenta (" + o.noise + " draw 0)" : o.init;
  md["force_evaluations"] = std::to_string(stepper.force_evaluations());
  md["curl_evaluations"] = std::to_string(stepper.curl_evaluations());
  io::write_atomic(o.out, out);
  return 0;
}

std::function<int()> add_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* s = app.add_subcommand("simulate", "Integrate particles with a splitting scheme in a force field");
  s->add_option("--scheme", o->scheme, "preset name or scheme string (see `cwm schemes`)")->required();
  s->add_option("--rotation", o->rotation, "R variant: " + variant_names<RotationVariant>() + " (default: the preset's)");
  s->add_option("--drift", o->drift, "A variant: " + variant_names<DriftVariant>() + " (default: the preset's)");
  s->add_option("--kick", o->kick, "B variant: " + variant_names<KickVariant>() + " (default: squashed)");
  s->add_option("--metric", o->metric, "metric: " + variant_names<Metric>() + " (default: poincare)");
  s->add_option("--metric-factors", o->factors,
                "metric factors: " + variant_names<MetricFactors>() + " (default: reference for seed, else exact)");
  s->add_option("--field", o->field, "field spec, e.g. hyperbolic-drive+rank2-curl:s=2 or world-model")->required();
  s->add_option("--weights", o->weights, "world-model weights (safetensors)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--dim", o->dim, "dimension D (default: from --init, the weights, or 16)");
  s->add_option("--dt", o->dt, "step h > 0")->required();
  s->add_option("--steps", o->steps, "number of steps")->required();
  s->add_option("--particles", o->particles, "number of particles B (required without --init)");
  s->add_option("--gamma", o->gamma, "friction (default 1)");
  s->add_option("--temperature", o->temperature, "T_c (default 0.1)");
  s->add_option("--beta-curl", o->beta_curl, "curl coupling beta (default 1)");
  s->add_option("--min-length", o->min_length, "CFL length l_min; > 0 enables the squashings (default 0)");
  s->add_option("--burn-in", o->burn_in, "steps left out of the moments (default 0)");
  s->add_option("--seed", o->seed, "seed of the Philox draws (default 0)");
  s->add_option("--noise", o->noise, "normal stream: philox or philox-ziggurat (default philox)");
  s->add_option("--init", o->init, "initial state: safetensors with z, p [B, D] (default: origin, thermal momenta)");
  s->add_option("--out", o->out, "output safetensors: z, p [B, D], mean_z2, mean_p2 [D]")->required();
  return [o] { return run_simulate(*o); };
}

const bool registered = register_command(200, add_simulate);
}  // namespace

}  // namespace cwm::cli
