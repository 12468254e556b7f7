// Fits the studies share: the least-squares slope of a log-log plot with its standard error, the
// asymptotic window of an order fit, and halving orders.
//
// Every study fits with these, on the log scale it reports (log2 h for orders in h, log10 t for
// growth rates, ln for probe counts): the slope does not depend on the base, its last bits do,
// and the committed numbers keep theirs.
#pragma once
#include <cstddef>
#include <utility>
#include <vector>

namespace cwm::study {

struct LineFit {
  double slope;     // NaN with fewer than min_points points
  double slope_se;  // standard error of the slope (NaN with two points: no residual)
  std::size_t points;
};

// Least-squares line y = a + b x through (x, y) pairs already on the fitted scales.
LineFit fit_line(const std::vector<std::pair<double, double>>& pts, std::size_t min_points = 3);

// The same on (ln x, ln y); x and y of equal length.
LineFit log_log_fit(const std::vector<double>& x, const std::vector<double>& y, std::size_t min_points = 2);

// The asymptotic window: the points (log_base x, log_base y) with x <= x_max (relative slack
// 1e-12, so a grid value equal to x_max counts) and y > floor; base 2 or 10.
std::vector<std::pair<double, double>> asymptotic_window(const std::vector<double>& x, const std::vector<double>& y,
                                                         double x_max, double floor, int base);

// Halving orders log2(e_{k-1} / e_k) of errors at step sizes halved from one to the next;
// entry 0 is NaN (no coarser error).
std::vector<double> halving_orders(const std::vector<double>& errors);

// An order read off the asymptotic regime only. A least-squares slope over the whole window
// (asymptotic_window) averages pre-asymptotic halvings in: BAOAB on the world model has halving
// orders 1.18, 1.70, 3.41, 1.90, 2.00, 2.00, 2.00 and a window slope of 2.14. The settled window
// is instead grown from the finest end of the window, one coarser point at a time, for as long as
// every local slope in it (the halving order between neighbours) stays within `tolerance` of their
// median; the order is the least-squares slope over it, with its standard error.
enum class OrderStatus {
  Asymptotic,     // a settled window of at least min_points points, order above 1/2
  NotConverging,  // settled, but the error does not fall (order <= 1/2): no order to report
  Unsettled,      // the finest local slopes already disagree (a non-monotone or kinked curve)
  TooFewPoints,   // fewer than min_points errors in the window
};
const char* to_string(OrderStatus s);

struct SettledOrder {
  OrderStatus status = OrderStatus::TooFewPoints;
  double order = 0, order_se = 0;  // NaN unless Asymptotic
  double h_min = 0, h_max = 0;     // the settled window's finest and coarsest step (NaN if none)
  std::size_t points = 0;          // points in the settled window
  bool reported() const { return status == OrderStatus::Asymptotic; }
};

// The halving orders of a settled window agree within this: the convergence study's default
// settle_tolerance and `cwm compare`'s rule, one constant so the two cannot drift apart.
inline constexpr double kSettleTolerance = 0.1;

// Over the points (x = step size, y = error) with x <= x_max and y > floor, in the order given
// (coarsest first); tolerance on the halving orders, min_points >= 3.
SettledOrder settled_order(const std::vector<double>& x, const std::vector<double>& y, double x_max, double floor,
                           double tolerance = kSettleTolerance, std::size_t min_points = 3);

}  // namespace cwm::study
