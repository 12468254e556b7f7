// The step loop: n steps of a Stepper, with an observer of whole steps and one of sub-steps, as
// Boost.Odeint's integrate_n_steps(stepper, system, x, t0, dt, n, observer).
//
//   integrate(stepper, z, p, field, noise, n, [&](const StepState<T>& s) { ... });
//
// The step observer is called after every step (s.step = 1 .. n; unlike Odeint, not at the start:
// the caller has the start state already) with the state and, lazily, the field's values there:
// s.phi() and s.values() are cached by the stepper after a step() and cost one evaluation after
// an advance() whose last kick was not at the final z. Phi::Skip runs advance() (no phi in the
// kicks' evaluations: cheaper for schemes that end with a drift); Phi::Evaluate runs step(). The
// two give the same z and p. An observer may throw to stop the loop (a diverged state, say).
#pragma once
#include "integrators/schemes/stepper.hpp"

namespace cwm {

enum class Phi { Evaluate, Skip };

template <class T>
struct StepState {
  long step;  // 1-based number of the step just taken
  const Mat<T>& z;
  const Mat<T>& p;
  Stepper<T>& stepper;
  const Field<T>& field;

  const FieldValues<T>& values() const { return stepper.values(z, field); }
  const Mat<T>& phi() const { return values().phi; }
};

// The default: observes nothing.
struct NoStepObserver {};

template <class T, class StepObserver = NoStepObserver, class SubObserver = NoSubStepObserver>
void integrate(Stepper<T>& stepper, Mat<T>& z, Mat<T>& p, const Field<T>& field, NoiseSource<T>& noise, long n,
               StepObserver&& on_step = {}, Phi phi = Phi::Evaluate, SubObserver&& on_substep = {}) {
  for (long i = 1; i <= n; ++i) {
    if (phi == Phi::Evaluate)
      stepper.step(z, p, field, noise, on_substep);
    else
      stepper.advance(z, p, field, noise, on_substep);
    if constexpr (!std::is_same_v<std::remove_cvref_t<StepObserver>, NoStepObserver>)
      on_step(StepState<T>{i, z, p, stepper, field});
  }
}

}  // namespace cwm
