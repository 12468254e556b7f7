// The energy envelope (energy_envelope.hpp), as the energy_drift study computes it.
#include "common/energy_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "common/fit.hpp"
#include "integrators/schemes/integrate.hpp"
#include "random/noise.hpp"

namespace cwm::study {

double g_inv(double r2) {
  const double o = std::max(1 - r2, 1e-6) / 2;
  return o * o;
}

std::vector<long> record_steps(long n, int per_decade) {
  std::set<long> s;
  for (long i = 1; i <= std::min(n, 10L); ++i) s.insert(i);
  const double dec = std::log10(double(n));
  for (int j = 0; j <= int(std::ceil(dec * per_decade)); ++j) {
    const long k = std::lround(std::pow(10.0, j / double(per_decade)));
    if (k >= 1 && k <= n) s.insert(k);
  }
  s.insert(n);
  return {s.begin(), s.end()};
}

EnergyTrace energy_trace(Stepper<double>& stepper, const Field<double>& field, const Start& s, double h, long n,
                         int per_decade, double fit_decades) {
  ZeroNoise<double> noise;
  Mat<double> z = s.z0, p = s.p0;
  const Index B = z.rows();
  const Mat<double> phi0 = stepper.values(z, field).phi;
  Vec<double> H0(B), H15(B);
  for (Index b = 0; b < B; ++b) {
    const double k = 0.5 * g_inv(z.row(b).squaredNorm()) * p.row(b).squaredNorm();
    H0(b) = phi0(b, 0) + k;
    H15(b) = 1.5 * phi0(b, 0) + k;
  }
  const std::vector<long> rec = record_steps(n, per_decade);
  EnergyTrace tr;
  size_t next = 0;
  double env = 0;
  integrate(stepper, z, p, field, noise, n, [&](const StepState<double>& st) {
    const long i = st.step;
    const Mat<double>& phi = st.phi();
    double emax = 0, emean = 0, e15 = 0, rmax = 0;
    for (Index b = 0; b < B; ++b) {
      const double r2 = z.row(b).squaredNorm();
      const double k = 0.5 * g_inv(r2) * p.row(b).squaredNorm();
      const double e = std::abs(phi(b, 0) + k - H0(b));
      emax = std::max(emax, e), emean += e / double(B);
      e15 = std::max(e15, std::abs(1.5 * phi(b, 0) + k - H15(b)));
      rmax = std::max(rmax, std::sqrt(r2));
    }
    if (!std::isfinite(emax)) emax = std::numeric_limits<double>::infinity();
    env = std::max(env, emax);
    tr.r_max_all = std::max(tr.r_max_all, rmax);
    if (next < rec.size() && rec[next] == i) {
      tr.step.push_back(i), tr.err_max.push_back(emax), tr.err_mean.push_back(emean), tr.envelope.push_back(env);
      tr.err15_max.push_back(e15), tr.r_max.push_back(rmax);
      ++next;
    }
  });
  tr.envelope_final = env;
  std::vector<std::pair<double, double>> pts;
  const double t_end = double(n) * h;
  for (size_t j = 0; j < tr.step.size(); ++j) {
    const double t = double(tr.step[j]) * h;
    if (t >= t_end * std::pow(10.0, -fit_decades) * (1 - 1e-12) && tr.envelope[j] > 0 && std::isfinite(tr.envelope[j]))
      pts.emplace_back(std::log10(t), std::log10(tr.envelope[j]));
  }
  const LineFit fit = fit_line(pts);
  tr.growth = fit.slope, tr.growth_se = fit.slope_se, tr.growth_points = fit.points;
  return tr;
}

}  // namespace cwm::study
