// solve(): argument checks, dispatch to a backend by name, and unpacking of the results.
#include "integrators/reference/solvers.hpp"

#include "integrators/reference/solver_backends.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cwm::reference {
namespace {

void check_inputs(const ContinuousModel& model, const Mat<double>& z0, const Mat<double>& p0, double t_end,
                  double rtol, double atol, const std::vector<double>& output_times) {
  if (z0.rows() < 1 || z0.cols() != model.dim() || p0.rows() != z0.rows() || p0.cols() != z0.cols())
    throw InputError("solve: z0 is " + std::to_string(z0.rows()) + "x" + std::to_string(z0.cols()) + ", p0 is " +
                     std::to_string(p0.rows()) + "x" + std::to_string(p0.cols()) + "; both must be B x " +
                     std::to_string(model.dim()) + " with B >= 1");
  if (!z0.allFinite() || !p0.allFinite()) throw InputError("solve: the initial state is not finite");
  if (!(t_end > 0.0) || !std::isfinite(t_end)) throw InputError("solve: t_end must be positive and finite");
  if (!(rtol > 0.0) || !(atol > 0.0)) throw InputError("solve: rtol and atol must be positive");
  for (size_t k = 0; k < output_times.size(); ++k) {
    const double t = output_times[k];
    if (!(t >= 0.0 && t <= t_end))
      throw InputError("solve: output time " + std::to_string(t) + " is outside [0, t_end]");
    if (k > 0 && t < output_times[k - 1]) throw InputError("solve: output times must be in increasing order");
  }
}

detail::BackendRun run_backend(const std::string& solver, const detail::BackendInput& in) {
  if (solver == "cvode-adams") return detail::run_cvode(in, detail::CvodeMethod::adams);
  if (solver == "cvode-bdf") return detail::run_cvode(in, detail::CvodeMethod::bdf);
  if (solver == "arkode-erk") return detail::run_arkode_erk(in);
  if (solver == "odeint-rk78") return detail::run_odeint_rk78(in);
  if (solver == "odeint-bs") return detail::run_odeint_bulirsch_stoer(in);
  std::string known;
  for (const auto& n : solver_names()) {
    if (!known.empty()) known += ", ";
    known += n;
  }
  throw InputError("unknown reference solver '" + solver + "' (known: " + known + ")");
}

}  // namespace

std::vector<std::string> solver_names() { return {"cvode-adams", "cvode-bdf", "arkode-erk", "odeint-rk78", "odeint-bs"}; }

Solution solve(const ContinuousModel& model, const std::string& solver, const Mat<double>& z0,
               const Mat<double>& p0, double t_end, double rtol, double atol,
               const std::vector<double>& output_times) {
  check_inputs(model, z0, p0, t_end, rtol, atol, output_times);
  const Index B = z0.rows();

  // The distinct positive times the backend must stop at; t = 0 is the initial state itself.
  std::vector<double> targets;
  for (double t : output_times)
    if (t > 0.0 && (targets.empty() || t > targets.back())) targets.push_back(t);
  if (targets.empty() || targets.back() < t_end) targets.push_back(t_end);

  const Vec<double> y0 = pack_state(z0, p0);
  const detail::BackendRun run = run_backend(solver, detail::BackendInput{model, B, y0, targets, rtol, atol});
  for (const Vec<double>& y : run.states)
    if (!y.allFinite()) throw std::runtime_error(solver + ": the solution is not finite");

  Solution s;
  s.steps = run.steps;
  s.rhs_evals = run.rhs_evals;
  unpack_state(run.states.back().data(), B, model.dim(), s.z, s.p);
  s.times = output_times;
  for (double t : output_times) {
    Mat<double> z, p;
    if (t == 0.0) {
      z = z0;
      p = p0;
    } else {
      const size_t k = size_t(std::lower_bound(targets.begin(), targets.end(), t) - targets.begin());
      unpack_state(run.states[k].data(), B, model.dim(), z, p);
    }
    s.z_at.push_back(std::move(z));
    s.p_at.push_back(std::move(p));
  }
  return s;
}

}  // namespace cwm::reference
