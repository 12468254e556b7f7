// Replica intervals and uncertainty-aware formatting (uncertainty.hpp).
#include "common/uncertainty.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace cwm::study {

MeanInterval replica_interval(const std::vector<double>& v, double level) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MeanInterval r{nan, nan, nan, nan, v.size()};
  if (v.empty()) return r;
  r.mean = 0;
  for (double x : v) r.mean += x / double(v.size());
  if (v.size() < 2 || !std::isfinite(r.mean)) return r;
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.se = std::sqrt(ss / double(v.size() - 1) / double(v.size()));
  const boost::math::students_t t(double(v.size() - 1));
  const double q = boost::math::quantile(t, 0.5 + level / 2);
  r.lo = r.mean - q * r.se, r.hi = r.mean + q * r.se;
  return r;
}

std::string format_significant(double value, int digits) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  return buf;
}

namespace {
// The decimal exponent of the error's last kept digit (format_with_error's rounding).
int error_last_digit(double se) {
  const int e = int(std::floor(std::log10(se)));
  const double lead = se / std::pow(10.0, e);
  return e - ((lead < 2.95) ? 1 : 0);  // 0.012 and 0.028 keep two digits, 0.04 one
}
}  // namespace

int supported_digits(double value, double se, int fallback) {
  if (!std::isfinite(value) || value == 0 || !(se > 0) || !std::isfinite(se)) return fallback;
  const int ve = int(std::floor(std::log10(std::abs(value))));
  return std::clamp(ve - error_last_digit(se) + 1, 1, 17);
}

std::string format_with_error(double value, double se, int fallback_digits) {
  if (!std::isfinite(value)) return format_significant(value, fallback_digits);
  if (!(se > 0) || !std::isfinite(se)) return format_significant(value, fallback_digits) + " (no error estimate)";
  const int e = int(std::floor(std::log10(se)));
  const int decimals = -error_last_digit(se);
  const int sig = e + decimals + 1;  // the error's kept digits: 1 or 2
  char buf[96];
  if (decimals >= 0 && decimals <= 6) {
    std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, value, decimals, se);
  } else if (decimals < 0 && std::abs(value) < 1e15) {
    // Rounded to the error's last digit: 12346 ± 250 -> "12350 ± 250".
    const double unit = std::pow(10.0, -decimals);
    std::snprintf(buf, sizeof buf, "%.0f ± %.0f", std::round(value / unit) * unit, std::round(se / unit) * unit);
  } else {
    // Large or tiny numbers: scientific notation with the error's digits.
    const int ve = value != 0 ? int(std::floor(std::log10(std::abs(value)))) : e;
    const int mant = std::max(0, ve - e + sig - 1);
    std::snprintf(buf, sizeof buf, "%.*e ± %.*e", mant, value, sig - 1, se);
  }
  return buf;
}

}  // namespace cwm::study
