// cwm reference: the continuous-time reference solution (SUNDIALS or Boost.Odeint) of the
// `stated` or `hamiltonian` model at T_c = 0 from an initial state, written as safetensors.
#include <cmath>

#include "cli/commands.hpp"
#include "cli/load_model.hpp"
#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/reference/solvers.hpp"
#include "io/safetensors.hpp"

namespace cwm::cli {

namespace {

struct ReferenceOptions {
  std::string model, solver, field, weights, metric = "poincare", init, out;
  std::string reference_version;
  double gamma = 0.0, beta_curl = 1.0, t_end = 0, rtol = 1e-10, atol = 1e-10;
};

std::string solver_list() {
  std::string s;
  for (const auto& n : reference::solver_names()) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

int run_reference(const ReferenceOptions& o) {
  const reference::ModelKind kind = reference::parse_model_kind(o.model);
  const reference::MetricKind metric = reference::parse_metric(o.metric);
  bool known = false;
  for (const auto& n : reference::solver_names()) known = known || n == o.solver;
  if (!known) throw InputError("unknown reference solver '" + o.solver + "' (known: " + solver_list() + ")");
  if (!(o.t_end > 0) || !std::isfinite(o.t_end)) throw InputError("--t-end must be positive and finite");
  if (!(o.rtol > 0) || !(o.atol > 0)) throw InputError("--rtol and --atol must be positive");
  if (!(o.gamma >= 0) || !std::isfinite(o.gamma)) throw InputError("--gamma must be >= 0, got " + std::to_string(o.gamma));
  if (!std::isfinite(o.beta_curl)) throw InputError("--beta-curl must be finite");

  const io::File f = io::read(o.init);
  for (const char* name : {"z", "p"})
    if (f.at(name).shape.size() != 2)
      throw InputError(o.init + ": tensor '" + name + "' has shape " + io::shape_string(f.at(name).shape) +
                       ", expected [B, D]");
  const Mat<double> z = io::as_matrix(f.at("z"), "z", f.at("z").shape);
  const Mat<double> p = io::as_matrix(f.at("p"), "p", f.at("z").shape);
  if (z.size() == 0) throw InputError(o.init + ": the state is empty");
  if (!z.allFinite() || !p.allFinite()) throw InputError(o.init + ": z or p is not finite");
  if (metric == reference::MetricKind::poincare)
    for (Index b = 0; b < z.rows(); ++b)
      if (!(z.row(b).norm() < 1.0))
        throw InputError(o.init + ": particle " + std::to_string(b) + " is outside the ball (|z| = " +
                         std::to_string(z.row(b).norm()) + ")");

  fields::install_world_model_field<double>(o.weights, o.reference_version);
  const auto field = fields::make_field<double>(o.field, int(z.cols()));
  const reference::ContinuousModel model(*field, {kind, metric, o.gamma, o.beta_curl});
  const reference::Solution s = reference::solve(model, o.solver, z, p, o.t_end, o.rtol, o.atol);

  io::File out;
  out.tensors["z"] = io::from_matrix(s.z, {s.z.rows(), s.z.cols()});
  out.tensors["p"] = io::from_matrix(s.p, {s.p.rows(), s.p.cols()});
  auto& md = out.metadata;
  md["model"] = reference::to_string(kind);
  md["metric"] = reference::to_string(metric);
  md["solver"] = o.solver;
  md["field"] = field->name();
  if (fields::spec_uses_world_model(o.field)) md["weights"] = o.weights;
  md["gamma"] = std::to_string(o.gamma);
  md["beta_curl"] = std::to_string(o.beta_curl);
  md["t_end"] = std::to_string(o.t_end);
  md["rtol"] = std::to_string(o.rtol);
  md["atol"] = std::to_string(o.atol);
  md["init"] = o.init;
  md["steps"] = std::to_string(s.steps);
  md["rhs_evals"] = std::to_string(s.rhs_evals);
  io::write_atomic(o.out, out);
  return 0;
}

std::function<int()> add_reference(CLI::App& app) {
  auto o = std::make_shared<ReferenceOptions>();
  auto* s = app.add_subcommand("reference", "Reference solution of a continuous model (T_c = 0) by an adaptive ODE solver");
  s->add_option("--model", o->model, "stated or hamiltonian")->required();
  s->add_option("--solver", o->solver, "cvode-adams, cvode-bdf, arkode-erk, odeint-rk78, odeint-bs")->required();
  s->add_option("--field", o->field, "field spec (see `cwm simulate --help`)")->required();
  s->add_option("--weights", o->weights, "world-model weights (safetensors)");
  add_reference_version_option(s, o->reference_version);
  s->add_option("--metric", o->metric, "poincare or flat (default: poincare; exact factors)");
  s->add_option("--gamma", o->gamma, "friction (default 0)");
  s->add_option("--beta-curl", o->beta_curl, "curl coupling beta (default 1)");
  s->add_option("--t-end", o->t_end, "end time > 0")->required();
  s->add_option("--rtol", o->rtol, "relative tolerance (default 1e-10)");
  s->add_option("--atol", o->atol, "absolute tolerance (default 1e-10)");
  s->add_option("--init", o->init, "initial state: safetensors with z, p [B, D]")->required();
  s->add_option("--out", o->out, "output safetensors: z, p [B, D] at t-end")->required();
  return [o] { return run_reference(*o); };
}

const bool registered = register_command(210, add_reference);
}  // namespace

}  // namespace cwm::cli
