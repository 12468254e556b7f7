// The flat oscillator's averages (flat_oscillator.hpp), as the sampling study computes them.
#include "common/flat_oscillator.hpp"

#include <cmath>

#include "integrators/fields/analytic.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"

namespace cwm::study {

FlatMoments flat_oscillator_moments(const Scheme& scheme, const StepParams& par, double omega, double kT, int batch,
                                    long burn, long steps, std::uint64_t seed) {
  Stepper<double> stepper(scheme, par);
  const fields::HarmonicField<double> field(1, omega);
  PhiloxNoise<double> noise(seed);
  Mat<double> z(batch, 1), p(batch, 1);
  noise.normal(z), noise.normal(p);  // start from the continuous law (omega = kT = 1 scale)
  z *= std::sqrt(kT) / omega, p *= std::sqrt(kT);
  FlatMoments a;
  integrate(stepper, z, p, field, noise, burn + steps, [&](const StepState<double>& st) {
    if (st.step <= burn) return;
    for (Index b = 0; b < z.rows(); ++b) {
      const double x = z(b, 0), q = p(b, 0);
      a.x2 += x * x, a.p2 += q * q;
      a.grad2 += std::pow(omega * omega * x, 2), a.lap += omega * omega;
      ++a.samples;
    }
  });
  a.x2 /= double(a.samples), a.p2 /= double(a.samples), a.grad2 /= double(a.samples), a.lap /= double(a.samples);
  return a;
}

}  // namespace cwm::study
