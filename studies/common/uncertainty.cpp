// Replica intervals and uncertainty-aware formatting (uncertainty.hpp).
#include "common/uncertainty.hpp"

#include <boost/math/distributions/normal.hpp>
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

ProportionInterval wilson_interval(long successes, long trials, double level) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ProportionInterval r{nan, nan, nan, successes, trials};
  if (trials <= 0 || successes < 0 || successes > trials) return r;
  const double n = double(trials), p = double(successes) / n;
  const double z = boost::math::quantile(boost::math::normal(), 0.5 + level / 2);
  const double z2 = z * z, denom = 1 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / denom;
  const double half = z / denom * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  r.fraction = p;
  // At 0 and n successes the bound is exact in closed form; clamping removes the rounding.
  r.lo = successes == 0 ? 0.0 : std::max(0.0, centre - half);
  r.hi = successes == trials ? 1.0 : std::min(1.0, centre + half);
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

int error_digits(double se) {
  if (!(se > 0) || !std::isfinite(se)) return 2;
  const int e = int(std::floor(std::log10(se)));
  return e - error_last_digit(se) + 1;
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

std::string format_concise(double value, double se, int fallback_digits) {
  if (std::isfinite(value) && se > 0 && std::isfinite(se)) {
    const int decimals = -error_last_digit(se);
    if (decimals >= 1 && decimals <= 9) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.*f(%.0f)", decimals, value, std::round(se * std::pow(10.0, decimals)));
      return buf;
    }
  }
  std::string text = format_with_error(value, se, fallback_digits);
  const std::string pm = "\u00b1";
  for (std::size_t at = text.find("±"); at != std::string::npos; at = text.find("±")) text.replace(at, std::string("±").size(), "+-");
  return text;
}

}  // namespace cwm::study
