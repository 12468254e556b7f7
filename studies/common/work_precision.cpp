// Cost at a target error (work_precision.hpp).
#include "common/work_precision.hpp"

#include <cmath>
#include <limits>

namespace cwm::study {

double cost_at_error(const std::vector<double>& errors, const std::vector<double>& costs, double target) {
  double prev_e = std::numeric_limits<double>::quiet_NaN(), prev_c = prev_e;
  for (std::size_t i = 0; i < errors.size() && i < costs.size(); ++i) {
    const double e = errors[i], c = costs[i];
    if (!(e > 0) || !(c > 0) || !std::isfinite(e) || !std::isfinite(c)) continue;
    if (e <= target) {
      if (std::isnan(prev_e)) return c;
      const double w = (std::log(target) - std::log(prev_e)) / (std::log(e) - std::log(prev_e));
      return std::exp(std::log(prev_c) + w * (std::log(c) - std::log(prev_c)));
    }
    prev_e = e, prev_c = c;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace cwm::study
