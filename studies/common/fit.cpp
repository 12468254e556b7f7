// Least-squares fits (fit.hpp). Closed-form sums rather than a QR solve: the sums, in point order,
// are what the committed results were computed with.
#include "common/fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace cwm::study {

namespace {

// The closed form as every study computed it. Kept out of line on purpose: inlined next to the
// standard error, g++ shares n sxx - sx^2 between the two and contracts the products into FMAs
// differently, which moves the last bit of committed slopes.
[[gnu::noinline]] double slope_of(const std::vector<std::pair<double, double>>& pts) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : pts) sx += x, sy += y, sxx += x * x, sxy += x * y;
  const double n = double(pts.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// sqrt(rss / (n - 2) / sum (x - mean x)^2) for the line of slope b through the means.
[[gnu::noinline]] double slope_error(const std::vector<std::pair<double, double>>& pts, double b) {
  const double n = double(pts.size());
  double mx = 0, my = 0;
  for (const auto& [x, y] : pts) mx += x / n, my += y / n;
  double rss = 0, sxx = 0;
  for (const auto& [x, y] : pts) {
    const double r = (y - my) - b * (x - mx);
    rss += r * r, sxx += (x - mx) * (x - mx);
  }
  return std::sqrt(rss / (n - 2) / sxx);
}

}  // namespace

LineFit fit_line(const std::vector<std::pair<double, double>>& pts, std::size_t min_points) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LineFit f{nan, nan, pts.size()};
  if (pts.size() < min_points || pts.size() < 2) return f;
  f.slope = slope_of(pts);
  if (pts.size() > 2) f.slope_se = slope_error(pts, f.slope);
  return f;
}

namespace {
// The slope of ln y against ln x as the studies computed it (logs taken inside the summing loop,
// which g++ contracts differently from sums over precomputed logs; see slope_of).
[[gnu::noinline]] double log_log_slope_of(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = double(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}
}  // namespace

LineFit log_log_fit(const std::vector<double>& x, const std::vector<double>& y, std::size_t min_points) {
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) pts.emplace_back(std::log(x[i]), std::log(y[i]));
  LineFit f{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(), pts.size()};
  if (x.size() != y.size() || pts.size() < min_points || pts.size() < 2) return f;
  f.slope = log_log_slope_of(x, y);
  if (pts.size() > 2) f.slope_se = slope_error(pts, f.slope);
  return f;
}

std::vector<std::pair<double, double>> asymptotic_window(const std::vector<double>& x, const std::vector<double>& y,
                                                         double x_max, double floor, int base) {
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (x[i] <= x_max * (1 + 1e-12) && y[i] > floor)
      pts.emplace_back(base == 2 ? std::log2(x[i]) : std::log10(x[i]), base == 2 ? std::log2(y[i]) : std::log10(y[i]));
  return pts;
}

std::vector<double> halving_orders(const std::vector<double>& errors) {
  std::vector<double> o(errors.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 1; k < errors.size(); ++k) o[k] = std::log2(errors[k - 1] / errors[k]);
  return o;
}

const char* to_string(OrderStatus s) {
  switch (s) {
    case OrderStatus::Asymptotic: return "asymptotic";
    case OrderStatus::NotConverging: return "not-converging";
    case OrderStatus::Unsettled: return "unsettled";
    case OrderStatus::TooFewPoints: return "too-few-points";
  }
  return "?";
}

SettledOrder settled_order(const std::vector<double>& x, const std::vector<double>& y, double x_max, double floor,
                           double tolerance, std::size_t min_points) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SettledOrder r;
  r.order = r.order_se = r.h_min = r.h_max = nan;
  std::vector<std::pair<double, double>> pts;  // (log2 x, log2 y), coarsest first
  std::vector<double> hs;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (x[i] <= x_max * (1 + 1e-12) && y[i] > floor && std::isfinite(y[i]))
      pts.emplace_back(std::log2(x[i]), std::log2(y[i])), hs.push_back(x[i]);
  min_points = std::max<std::size_t>(min_points, 3);
  if (pts.size() < min_points) {
    r.points = pts.size();
    return r;
  }
  // local[i]: the slope between points i and i + 1 (the halving order on a halving grid).
  std::vector<double> local;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i)
    local.push_back((pts[i + 1].second - pts[i].second) / (pts[i + 1].first - pts[i].first));
  auto settled = [&](std::size_t first) {  // local slopes first..end within tolerance of their median
    std::vector<double> v(local.begin() + std::ptrdiff_t(first), local.end());
    std::sort(v.begin(), v.end());
    const double med = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    return std::all_of(v.begin(), v.end(), [&](double q) { return std::abs(q - med) <= tolerance; });
  };
  std::size_t first = local.size() - (min_points - 1);  // the finest min_points points
  if (!settled(first)) {
    r.status = OrderStatus::Unsettled;
    r.points = 0;
    return r;
  }
  while (first > 0 && settled(first - 1)) --first;
  const std::vector<std::pair<double, double>> window(pts.begin() + std::ptrdiff_t(first), pts.end());
  const LineFit f = fit_line(window);
  r.points = window.size();
  r.h_max = hs[first], r.h_min = hs.back();
  if (!(f.slope > 0.5)) {
    r.status = OrderStatus::NotConverging;
    return r;
  }
  r.status = OrderStatus::Asymptotic;
  r.order = f.slope, r.order_se = f.slope_se;
  return r;
}

}  // namespace cwm::study
