#include "common/start_states.hpp"

#include <cmath>

#include "random/noise.hpp"

namespace cwm::study {

Start make_start(int B, int D, double r_min, double r_max, double speed, std::uint64_t seed) {
  PhiloxNoise<double> noise(seed);
  Start s{Mat<double>(B, D), Mat<double>(B, D)};
  Mat<double> v(B, D), u(B, 1);
  noise.normal(s.z0), noise.normal(v), noise.normal(u);
  for (Index b = 0; b < B; ++b) {
    // A normal draw mapped to a uniform on [0, 1) through its CDF.
    const double r = r_min + (r_max - r_min) * 0.5 * std::erfc(-u(b, 0) / std::sqrt(2.0));
    s.z0.row(b) *= r / s.z0.row(b).norm();
    const double o = 0.5 * (1 - r * r);  // lambda^-1
    s.p0.row(b) = (speed / v.row(b).norm() / (o * o)) * v.row(b);
  }
  return s;
}

}  // namespace cwm::study
