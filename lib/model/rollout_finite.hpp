// The rollout's outputs must be numbers. With valid inputs (finite, |z0| < 1, router weights on
// the simplex) the reference can still overflow for some weights and inputs, and a NaN written
// into an output file is silently wrong downstream; both doors (`cwm rollout`, the Python
// module's Model.rollout) call this before they hand anything out, so the user gets one named
// error with the same message instead of a partial or NaN-filled result.
#pragma once
#include <stdexcept>

#include "model/rollout.hpp"

namespace cwm {

// The reference computation itself produced NaN or Inf (not a bad input: the inputs passed
// read_rollout_inputs). The CLI reports it as "cwm: error: <message>", Python as RuntimeError.
struct NonFiniteRolloutError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws NonFiniteRolloutError naming the first output (and its b, t) that is not finite.
void require_finite_rollout(const RolloutOutput<double>& o);

}  // namespace cwm
