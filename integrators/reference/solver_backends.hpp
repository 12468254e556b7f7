// The solver libraries behind solve() (solvers.hpp). Each backend integrates the flattened state
// y from t = 0 and returns the state at every target time (increasing, all > 0), stopping at
// each exactly.
#pragma once
#include "core/types.hpp"
#include "integrators/reference/continuous_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cwm::reference::detail {

// A right-hand side that is not finite is a failure, not a step to retry: a solver that cut
// its step at a NaN would creep towards the first bad point until it ran out of steps.
inline void check_rhs_finite(const double* dydt, Index n, double t) {
  for (Index k = 0; k < n; ++k)
    if (!std::isfinite(dydt[k]))
      throw std::runtime_error("the right-hand side is not finite at t = " + std::to_string(t));
}

struct BackendRun {
  std::vector<Vec<double>> states;  // one per target
  long steps = 0;
  long rhs_evals = 0;
};

struct BackendInput {
  const ContinuousModel& model;
  Index batch;
  Vec<double> y0;
  std::vector<double> targets;
  double rtol, atol;
};

enum class CvodeMethod { adams, bdf };

BackendRun run_cvode(const BackendInput& in, CvodeMethod method);
BackendRun run_arkode_erk(const BackendInput& in);
BackendRun run_odeint_rk78(const BackendInput& in);
BackendRun run_odeint_bulirsch_stoer(const BackendInput& in);

}  // namespace cwm::reference::detail
