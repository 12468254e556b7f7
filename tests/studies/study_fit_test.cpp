// The studies' fit module (studies/common/fit.hpp): slope, its standard error, the asymptotic
// window and halving orders.
#include <gtest/gtest.h>

#include <cmath>

#include "common/fit.hpp"

namespace cwm::study {
namespace {

TEST(StudyFit, AnExactLineHasItsSlopeAndNoError) {
  std::vector<std::pair<double, double>> pts;
  for (int k = 0; k < 6; ++k) pts.emplace_back(-k, 0.5 - 2.0 * k);  // error ~ h^2 on log2 scales
  const LineFit f = fit_line(pts);
  EXPECT_NEAR(f.slope, 2.0, 1e-14);
  EXPECT_NEAR(f.slope_se, 0.0, 1e-7);
  EXPECT_EQ(f.points, 6u);
}

TEST(StudyFit, StandardErrorIsTheTextbookOne) {
  // y = x + (+-1 alternating): slope 1 + small, se = sqrt(rss / (n - 2) / sum (x - mean)^2).
  const std::vector<std::pair<double, double>> pts = {{0, 1}, {1, 0}, {2, 3}, {3, 2}};
  const LineFit f = fit_line(pts);
  const double mx = 1.5, sxx = (0 - mx) * (0 - mx) + (1 - mx) * (1 - mx) + (2 - mx) * (2 - mx) + (3 - mx) * (3 - mx);
  double sxy = 0, my = 1.5;
  for (const auto& [x, y] : pts) sxy += (x - mx) * (y - my);
  const double b = sxy / sxx, a = my - b * mx;
  double rss = 0;
  for (const auto& [x, y] : pts) rss += std::pow(y - a - b * x, 2);
  EXPECT_NEAR(f.slope, b, 1e-14);
  EXPECT_NEAR(f.slope_se, std::sqrt(rss / 2 / sxx), 1e-14);
}

TEST(StudyFit, TooFewPointsHaveNoSlope) {
  EXPECT_TRUE(std::isnan(fit_line({{0, 0}, {1, 1}}).slope));
  const LineFit two = fit_line({{0, 0}, {1, 3}}, 2);
  EXPECT_DOUBLE_EQ(two.slope, 3.0);
  EXPECT_TRUE(std::isnan(two.slope_se));
}

TEST(StudyFit, LogLogFitAndWindowAndHalvingOrders) {
  const std::vector<double> h = {0.5, 0.25, 0.125, 0.0625, 0.03125};
  std::vector<double> e;
  for (double x : h) e.push_back(3 * x * x * x);
  EXPECT_NEAR(log_log_fit(h, e).slope, 3.0, 1e-12);
  const auto w = asymptotic_window(h, e, 0.125, 1e-300, 2);
  ASSERT_EQ(w.size(), 3u);  // h <= 0.125 (0.125 itself counts)
  EXPECT_DOUBLE_EQ(w[0].first, -3.0);
  const std::vector<double> o = halving_orders(e);
  EXPECT_TRUE(std::isnan(o[0]));
  for (size_t k = 1; k < o.size(); ++k) EXPECT_NEAR(o[k], 3.0, 1e-12);
}

// Errors with the halving orders given (coarsest first), starting at e0 on h = 2^-1, 2^-2, ...
void halving_curve(const std::vector<double>& orders, std::vector<double>& h, std::vector<double>& e) {
  h = {0.5}, e = {1.0};
  for (double q : orders) h.push_back(h.back() / 2), e.push_back(e.back() / std::exp2(q));
}

TEST(StudyFit, SettledOrderSkipsThePreAsymptoticHalvings) {
  // BAOAB on the world model (issue 15): the window slope is pulled to 2.14 by 3.41; the settled
  // window is the finest four halvings (1.92 lies within 0.1 of their median 2.00).
  std::vector<double> h, e;
  halving_curve({1.18, 1.70, 3.41, 1.92, 2.00, 2.00, 2.00}, h, e);
  const SettledOrder s = settled_order(h, e, 1.0, 0.0);
  ASSERT_EQ(s.status, OrderStatus::Asymptotic);
  EXPECT_EQ(s.points, 5u);
  EXPECT_DOUBLE_EQ(s.h_min, h.back());
  EXPECT_DOUBLE_EQ(s.h_max, h[3]);
  EXPECT_NEAR(s.order, 1.98, 0.03);
  EXPECT_GT(s.order_se, 0.0);
  EXPECT_LT(s.order_se, 0.05);
  // The least-squares slope over every point is what the study used to report.
  EXPECT_GT(log_log_fit(h, e).slope, 2.1);
}

TEST(StudyFit, SettledOrderIsExactOnAPowerLaw) {
  std::vector<double> h, e;
  halving_curve({2, 2, 2, 2, 2}, h, e);
  const SettledOrder s = settled_order(h, e, 1.0, 0.0);
  ASSERT_TRUE(s.reported());
  EXPECT_EQ(s.points, h.size());
  EXPECT_NEAR(s.order, 2.0, 1e-12);
  // x_max and the floor cut the window before the settling does.
  const SettledOrder cut = settled_order(h, e, 0.125, e[5] * 1.5);
  EXPECT_EQ(cut.points, 3u);  // h = 0.125, 0.0625 and 0.03125; 0.015625 lies under the floor
  EXPECT_DOUBLE_EQ(cut.h_max, 0.125);
  EXPECT_DOUBLE_EQ(cut.h_min, 0.03125);
}

TEST(StudyFit, SettledOrderRefusesNonMonotoneAndGrowingErrors) {
  std::vector<double> h, e;
  // The seed preset on the world model: falls, then rises; no order, not "1.05".
  halving_curve({1.5, 1.2, 0.4, -0.6, -1.0}, h, e);
  EXPECT_EQ(settled_order(h, e, 1.0, 0.0).status, OrderStatus::Unsettled);
  EXPECT_TRUE(std::isnan(settled_order(h, e, 1.0, 0.0).order));
  // An error that grows like 1/h settles at order -1: not converging, and no order reported.
  halving_curve({-1, -1, -1, -1}, h, e);
  const SettledOrder g = settled_order(h, e, 1.0, 0.0);
  EXPECT_EQ(g.status, OrderStatus::NotConverging);
  EXPECT_FALSE(g.reported());
  EXPECT_TRUE(std::isnan(g.order));
  EXPECT_EQ(g.points, 5u);
  // Two points are not a window.
  EXPECT_EQ(settled_order({0.5, 0.25}, {1.0, 0.25}, 1.0, 0.0).status, OrderStatus::TooFewPoints);
  EXPECT_STREQ(to_string(OrderStatus::Unsettled), "unsettled");
}

}  // namespace
}  // namespace cwm::study
