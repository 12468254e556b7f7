// Long-run averages of a scheme on the flat harmonic oscillator Phi = 1/2 omega^2 x^2 in one
// dimension (the sampling study's part 1, shared with `cwm compare`).
//
// A batch starts from the continuous law (x ~ N(0, kT / omega^2), p ~ N(0, kT)), runs burn-in
// steps, then `steps` steps over which the averages are taken, every draw from Philox(seed). The
// exact values are <x^2> = kT / omega^2 and <p^2> = kT; the kinetic temperature is <p^2>, the
// configurational one <|grad Phi|^2> / <Laplacian Phi>.
#pragma once
#include <cstdint>

#include "integrators/schemes/stepper.hpp"

namespace cwm::study {

struct FlatMoments {
  double x2 = 0, p2 = 0;      // <x^2>, <p^2>
  double grad2 = 0, lap = 0;  // <|grad Phi|^2>, <Laplacian Phi>
  long samples = 0;
};

// `par` must be for the flat metric with T_c = kT.
FlatMoments flat_oscillator_moments(const Scheme& scheme, const StepParams& par, double omega, double kT, int batch,
                                    long burn, long steps, std::uint64_t seed);

}  // namespace cwm::study
