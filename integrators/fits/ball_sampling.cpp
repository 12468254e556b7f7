// Uniform sampling of the ball (ball_sampling.hpp).
#include "integrators/fits/ball_sampling.hpp"

#include <cmath>

#include "random/philox.hpp"

namespace cwm::fits {

Mat<double> sample_ball(Index n, int dim, double radius, std::uint64_t seed, std::uint64_t stream) {
  if (n < 1) throw InputError("ball sampling: need at least one sample, got " + std::to_string(n));
  if (dim < 1) throw InputError("ball sampling: dimension must be >= 1, got " + std::to_string(dim));
  if (!(radius > 0)) throw InputError("ball sampling: radius must be > 0, got " + std::to_string(radius));
  Mat<double> z(n, dim);
  for (Index b = 0; b < n; ++b) {
    double norm2 = 0;
    for (int d = 0; d < dim; ++d) {
      z(b, d) = philox_normal(seed, 2 * stream, std::uint64_t(b), std::uint64_t(d));
      norm2 += z(b, d) * z(b, d);
    }
    const double u = philox_normal_uniform(seed, 2 * stream + 1, std::uint64_t(b), 0);
    // |g| = 0 has probability zero but would divide by zero; such a row becomes the origin.
    const double scale = norm2 > 0 ? radius * std::pow(u, 1.0 / dim) / std::sqrt(norm2) : 0.0;
    z.row(b) *= scale;
  }
  return z;
}

}  // namespace cwm::fits
