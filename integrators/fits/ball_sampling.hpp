// Seeded uniform samples in the Euclidean ball |z| < rho of R^D, the points of the Hodge fits.
//
// Sampling law: z = rho U^(1/D) g / |g| with g ~ N(0, I_D) and U ~ Uniform(0, 1) independent,
// which is the uniform distribution on the ball (|z| has density D r^(D-1) / rho^D, the direction
// is uniform on the sphere). Draws come from Philox (random/noise.hpp):
//   g_d = philox_normal(seed, 2 stream, b, d),   U = Phi(philox_normal(seed, 2 stream + 1, b, 0)),
// Phi the standard normal CDF. Row b is a pure function of (seed, stream, b), so the first n rows
// do not depend on how many are drawn; distinct streams give independent point sets (the fit
// uses stream 0, the held-out evaluation stream 1).
//
// In high dimension the uniform law puts most points near the sphere (the median radius is
// rho 2^(-1/D), 0.96 rho for D = 16): the fractions are L^2(ball) quantities and are weighted
// accordingly.
#pragma once
#include <cstdint>

#include "core/types.hpp"

namespace cwm::fits {

Mat<double> sample_ball(Index n, int dim, double radius, std::uint64_t seed, std::uint64_t stream = 0);

}  // namespace cwm::fits
