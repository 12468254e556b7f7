// Boost.Odeint backends (solver_backends.hpp): a controlled Runge-Kutta-Fehlberg 7(8) and
// Bulirsch-Stoer extrapolation, both driven by integrate_adaptive from target to target so
// that each target is hit exactly. integrate_adaptive has no step limit of its own; an
// observer enforces kMaxSolverSteps. Odeint's own failures (a step size that cannot be found)
// arrive as exceptions and are re-thrown as runtime_errors naming the solver, as are a throwing
// or non-finite right-hand side.
#include "integrators/reference/solver_backends.hpp"
#include "integrators/reference/solvers.hpp"

#include <boost/numeric/odeint.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace cwm::reference::detail {
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;

struct TooManySteps : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class Stepper>
BackendRun run_odeint(const BackendInput& in, Stepper stepper, const char* solver) {
  BackendRun run;
  const auto system = [&](const State& x, State& dxdt, double t) {
    dxdt.resize(x.size());
    in.model.rhs(x.data(), dxdt.data(), in.batch);
    check_rhs_finite(dxdt.data(), Index(dxdt.size()), t);
    ++run.rhs_evals;
  };
  long observed = 0;
  const auto observer = [&](const State& /*x*/, double /*t*/) {
    if (++observed > kMaxSolverSteps)
      throw TooManySteps(std::string(solver) + ": more than " + std::to_string(kMaxSolverSteps) + " steps");
  };

  State x(in.y0.data(), in.y0.data() + in.y0.size());
  double t = 0.0;
  try {
    for (const double tout : in.targets) {
      // A first step of 1/100 of the segment; the controller shrinks or grows it at once.
      run.steps += long(odeint::integrate_adaptive(stepper, system, x, t, tout, 0.01 * (tout - t), observer));
      t = tout;
      run.states.emplace_back(Eigen::Map<const Vec<double>>(x.data(), Index(x.size())));
    }
  } catch (const TooManySteps&) {
    throw;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(solver) + ": " + e.what());
  }
  return run;
}

}  // namespace

BackendRun run_odeint_rk78(const BackendInput& in) {
  return run_odeint(in, odeint::make_controlled(in.atol, in.rtol, odeint::runge_kutta_fehlberg78<State>()),
                    "odeint-rk78");
}

BackendRun run_odeint_bulirsch_stoer(const BackendInput& in) {
  return run_odeint(in, odeint::bulirsch_stoer<State>(in.atol, in.rtol), "odeint-bs");
}

}  // namespace cwm::reference::detail
