// The solver libraries behind solve() (solvers.hpp). Each backend integrates the flattened state
// y from t = 0 and returns the state at every target time (increasing, all > 0), stopping at
// each exactly.
#pragma once
#include "core/types.hpp"
#include "integrators/reference/continuous_model.hpp"

#include <vector>

namespace cwm::reference::detail {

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
