// Reproducible rollout inputs, the recipe of `cwm sample-inputs` (and of the studies that roll
// the model out from random starts): directions uniform on the sphere, radii uniform in
// [0, r_max), standard normal actions, router weights softmax(2 xi), all from Philox(seed).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "random/noise.hpp"
#include "model/config.hpp"
#include "model/world_model.hpp"

namespace cwm {

struct RolloutInputs {
  Mat<double> z0, actions, rw0;  // [B, D], [B, H*A], [B, K]
};

inline RolloutInputs sample_rollout_inputs(const ModelConfig& c, Index B, Index H, double r_max, std::uint64_t seed) {
  PhiloxNoise<double> noise(seed);
  RolloutInputs in{Mat<double>(B, c.latent_dim), Mat<double>(B, H * c.action_width()), Mat<double>(B, c.num_charts)};
  Mat<double> r(B, c.num_charts), u(B, 1);
  noise.normal(in.z0), noise.normal(in.actions), noise.normal(r), noise.normal(u);
  for (Index b = 0; b < B; ++b) {
    const double radius = r_max * 0.5 * std::erfc(-u(b, 0) / std::sqrt(2.0));  // uniform in [0, r_max)
    in.z0.row(b) *= radius / std::max(in.z0.row(b).norm(), 1e-12);
  }
  in.rw0 = softmax_rows(Mat<double>(2.0 * r));
  return in;
}

}  // namespace cwm
