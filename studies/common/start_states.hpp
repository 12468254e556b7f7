// Initial conditions shared by the deterministic studies (convergence, energy_drift): B points in
// the ball with directions uniform on the sphere and radii uniform in [r_min, r_max), moving with
// a fixed Euclidean speed |dz/dt| in uniform directions. Every draw is a Philox draw of `seed`.
#pragma once
#include <cstdint>

#include "core/types.hpp"

namespace cwm::study {

struct Start {
  Mat<double> z0, p0;  // [B, D]; p0 = lambda^2 v0 with the exact metric
};

Start make_start(int B, int D, double r_min, double r_max, double speed, std::uint64_t seed);

}  // namespace cwm::study
