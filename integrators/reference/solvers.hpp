// Reference solutions of the continuous models (continuous_model.hpp) by general-purpose adaptive
// ODE solvers, against which the splitting schemes are measured.
//
//   cvode-adams  SUNDIALS CVODE, variable-order Adams-Moulton (orders 1-12), fixed-point iteration
//   cvode-bdf    SUNDIALS CVODE, BDF (orders 1-5), Newton iteration with a dense direct linear
//                solver and CVODE's difference-quotient Jacobian
//   arkode-erk   SUNDIALS ARKODE ERKStep with the Fehlberg 13-stage order-8 (embedded 7) table,
//                the highest-order explicit table SUNDIALS 6.4 ships
//   odeint-rk78  Boost.Odeint controlled runge_kutta_fehlberg78, integrate_adaptive
//   odeint-bs    Boost.Odeint bulirsch_stoer (adaptive order and step), integrate_adaptive
//
// Every solver starts at t = 0 and stops exactly at each requested output time and at t_end
// (SUNDIALS through a stop time, Odeint by integrating segment by segment), so no result is an
// interpolant. rtol / atol are passed to each solver's own error norm (weighted RMS for SUNDIALS,
// max norm for Odeint), so equal tolerances give comparable, not identical, accuracy.
#pragma once
#include "core/types.hpp"
#include "integrators/reference/continuous_model.hpp"

#include <string>
#include <vector>

namespace cwm::reference {

struct Solution {
  Mat<double> z, p;                        // at t_end, [B, D]
  std::vector<double> times;               // the requested output times
  std::vector<Mat<double>> z_at, p_at;     // the states at `times`
  long steps = 0;                          // accepted internal steps
  long rhs_evals = 0;                      // right-hand-side evaluations (Jacobian ones included)
};

// No solve may take more internal steps than this; exceeding it is a runtime_error.
inline constexpr long kMaxSolverSteps = 5'000'000;

std::vector<std::string> solver_names();

// Integrates `model` from (z0, p0) at t = 0 to t_end. Unknown solver names, inconsistent shapes,
// non-positive tolerances or t_end, and output times outside [0, t_end] or out of order throw
// InputError; a solver failure (error-test or convergence failures, too much work, a throwing
// right-hand side, a non-finite result) throws std::runtime_error naming the solver and the flag.
Solution solve(const ContinuousModel& model, const std::string& solver, const Mat<double>& z0,
               const Mat<double>& p0, double t_end, double rtol, double atol,
               const std::vector<double>& output_times = {});

}  // namespace cwm::reference
