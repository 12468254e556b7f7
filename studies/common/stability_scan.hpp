// The largest stable step of a scheme on a field, and how it was found (`cwm compare`).
//
// A step h is stable when a frictionless, noiseless run (gamma = 0, T_c = 0: no friction to hide a
// growing mode) from the given start states for t_horizon time units keeps every particle finite,
// below the ball's projection radius (a particle held at the clamp is no longer integrated) and
// with an energy error |H - H(0)| no larger than max(1, |H(0)|). The scan doubles h from h_min
// until a step is unstable or h_max is reached, then bisects (geometric midpoints) between the
// last stable and the first unstable step. Stability need not be monotone in h: the result is the
// largest stable step below the first unstable one the doubling met.
#pragma once
#include <string>
#include <vector>

#include "common/start_states.hpp"
#include "integrators/schemes/presets.hpp"

namespace cwm::study {

struct StabilityScan {
  double largest_stable = 0;    // NaN: unstable at every h tried
  double first_unstable = 0;    // +inf: stable at every h tried
  std::vector<double> tried;    // in the order tried
  std::vector<bool> stable;     // one per tried
  std::string method;           // how the result was found, for tables and CSV headers
};

bool stable_at(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field, double beta,
               const Start& s, double h, double t_horizon);

StabilityScan scan_stability(const Scheme& scheme, const SchemeVariants& variants, const Field<double>& field,
                             double beta, const Start& s, double h_min, double h_max, int bisections,
                             double t_horizon);

}  // namespace cwm::study
