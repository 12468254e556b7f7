// prepare_reference / run_reference (reference_run.hpp): the logic of `cwm reference`, moved here
// from lib/cli/cmd_reference.cpp so that the Python module runs the very same code.
#include "integrators/reference/reference_run.hpp"

#include <cmath>

#include "integrators/fields/field_spec.hpp"
#include "grad/world_model_spec.hpp"
#include "integrators/reference/solvers.hpp"
#include "runs/simulate.hpp"

namespace cwm::reference {

namespace {

std::string solver_list() {
  std::string s;
  for (const auto& n : solver_names()) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

}  // namespace

ReferenceRun prepare_reference(ReferenceOptions o) {
  ReferenceRun r;
  r.kind = parse_model_kind(o.model);
  r.metric = parse_metric(o.metric);
  bool known = false;
  for (const auto& n : solver_names()) known = known || n == o.solver;
  if (!known) throw InputError("unknown reference solver '" + o.solver + "' (known: " + solver_list() + ")");
  if (!(o.t_end > 0) || !std::isfinite(o.t_end)) throw InputError("--t-end must be positive and finite");
  if (!(o.rtol > 0) || !(o.atol > 0)) throw InputError("--rtol and --atol must be positive");
  if (!(o.gamma >= 0) || !std::isfinite(o.gamma)) throw InputError("--gamma must be >= 0, got " + std::to_string(o.gamma));
  if (!std::isfinite(o.beta_curl)) throw InputError("--beta-curl must be finite");

  const InitialState s = read_initial_state(o.init_tensors ? *o.init_tensors : io::read(o.init), o.init);
  if (r.metric == MetricKind::poincare) check_inside_ball(s.z, o.init);
  r.z = s.z, r.p = s.p;

  fields::install_world_model_field<double>(o.weights, o.reference_version);
  r.field = fields::make_field<double>(o.field, int(r.z.cols()));
  r.options = std::move(o);
  return r;
}

io::File run_reference(const ReferenceRun& r) {
  const ReferenceOptions& o = r.options;
  const ContinuousModel model(*r.field, {r.kind, r.metric, o.gamma, o.beta_curl});
  const Solution s = solve(model, o.solver, r.z, r.p, o.t_end, o.rtol, o.atol);

  io::File out;
  out.tensors["z"] = io::from_matrix(s.z, {s.z.rows(), s.z.cols()});
  out.tensors["p"] = io::from_matrix(s.p, {s.p.rows(), s.p.cols()});
  auto& md = out.metadata;
  md["model"] = to_string(r.kind);
  md["metric"] = to_string(r.metric);
  md["solver"] = o.solver;
  md["field"] = r.field->name();
  if (fields::spec_uses_world_model(o.field)) md["weights"] = o.weights;
  md["gamma"] = std::to_string(o.gamma);
  md["beta_curl"] = std::to_string(o.beta_curl);
  md["t_end"] = std::to_string(o.t_end);
  md["rtol"] = std::to_string(o.rtol);
  md["atol"] = std::to_string(o.atol);
  md["init"] = o.init;
  md["steps"] = std::to_string(s.steps);
  md["rhs_evals"] = std::to_string(s.rhs_evals);
  return out;
}

}  // namespace cwm::reference
