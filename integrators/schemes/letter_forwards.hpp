// The forward column of the letter table (schemes/letters.hpp): what each letter does to (z, p)
// inside the Stepper, and its linearisation on the flat harmonic oscillator (the sampling
// study's exact stationary covariance). Row i here is row i of kLetters; the static_assert below
// fails the build when a letter is added to one table and not the other.
//
// A forward sees the step through a context `c` (Stepper's SubStepContext): c.z(), c.p(), the
// field, the noise, the step parameters, and the stepper's cache (c.values(), c.net_kick(),
// c.ensure_curl(), c.positions_moved()), so that a kick at an unchanged position reuses the
// last evaluation.
#pragma once
#include <Eigen/Dense>
#include <array>

#include "integrators/schemes/letters.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/kick.hpp"
#include "integrators/substeps/risk_metric.hpp"
#include "integrators/substeps/rotation.hpp"
#include "integrators/substeps/thermostat.hpp"

namespace cwm {

// B: p <- p - tau kick(z), the kick of the cached evaluation.
template <class C>
void kick_forward(C& c, double tau) {
  c.values();
  kick(c.p(), c.net_kick(), tau);
}

// R: the curl rotation, skipped when the rotation is off or the field has no curl.
template <class C>
void rotation_forward(C& c, double tau) {
  const auto& par = c.params();
  if (!par.rotation_on || !c.field().has_curl()) return;
  c.ensure_curl();
  if (c.planes())
    rotate_planes(c.p(), c.z(), *c.planes(), tau, par.beta_curl, par.rotation, par.geometry());
  else
    rotate(c.p(), c.z(), c.curl(), tau, par.beta_curl, par.rotation, par.geometry());
}

// A: the drift; every cached field value is stale afterwards.
template <class C>
void drift_forward(C& c, double tau) {
  const auto& par = c.params();
  drift(c.z(), c.p(), tau, par.drift, par.V_alg, par.geometry(), c.risk_scale());
  c.positions_moved();
}

// O: the exact Ornstein-Uhlenbeck step (c2 replaced by the parameters' override if any).
template <class C>
void thermostat_forward(C& c, double tau) {
  const auto& par = c.params();
  OUCoefficients k = ou_coefficients(par.gamma, tau, par.T_c);
  if (par.c2_override) k.c2 = *par.c2_override;
  thermostat(c.p(), c.z(), k, par.cf_max, par.geometry(), c.noise(), c.xi(), c.risk_scale());
}

// One sub-step on (x, p) for Phi = 1/2 omega^2 x^2 on the flat line: s <- L s + noise with
// covariance W.
struct HarmonicOscillator {
  double omega = 1, gamma = 1, kT = 1;
};
using HarmonicMap = void (*)(double tau, const HarmonicOscillator& o, Eigen::Matrix2d& L, Eigen::Matrix2d& W);

template <class C>
struct LetterForward {
  char symbol;
  void (*apply)(C& c, double tau);
  HarmonicMap harmonic;  // L and W start as the identity and zero
};

template <class C>
inline constexpr std::array<LetterForward<C>, kLetters.size()> kLetterForwards = {{
    {'B', &kick_forward<C>,
     [](double tau, const HarmonicOscillator& o, Eigen::Matrix2d& L, Eigen::Matrix2d&) { L(1, 0) = -tau * o.omega * o.omega; }},
    {'R', &rotation_forward<C>, [](double, const HarmonicOscillator&, Eigen::Matrix2d&, Eigen::Matrix2d&) {}},  // no curl
    {'A', &drift_forward<C>,
     [](double tau, const HarmonicOscillator&, Eigen::Matrix2d& L, Eigen::Matrix2d&) { L(0, 1) = tau; }},
    {'O', &thermostat_forward<C>,
     [](double tau, const HarmonicOscillator& o, Eigen::Matrix2d& L, Eigen::Matrix2d& W) {
       const OUCoefficients k = ou_coefficients(o.gamma, tau, o.kT);
       L(1, 1) = k.c1;
       W(1, 1) = k.c2 * k.c2;
     }},
}};

// Whether row i of the forwards is row i of kLetters (the Stepper static_asserts it).
template <class C>
constexpr bool forwards_match_letters() {
  for (std::size_t i = 0; i < kLetters.size(); ++i)
    if (kLetterForwards<C>[i].symbol != kLetters[i].symbol) return false;
  return true;
}

}  // namespace cwm
