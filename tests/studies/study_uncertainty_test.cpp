// Replica intervals, uncertainty-aware formatting and the cost at a target error.
#include <gtest/gtest.h>

#include <cmath>

#include "common/uncertainty.hpp"
#include "common/work_precision.hpp"

namespace cwm::study {
namespace {

TEST(Uncertainty, ReplicaIntervalIsTheStudentTInterval) {
  const MeanInterval m = replica_interval({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // sd = sqrt(5/3), se = sd / 2, t_{0.975, 3} = 3.182446305284263
  EXPECT_NEAR(m.se, std::sqrt(5.0 / 3.0) / 2, 1e-15);
  EXPECT_NEAR(m.hi - m.mean, 3.182446305284263 * m.se, 1e-12);
  EXPECT_NEAR(m.mean - m.lo, m.hi - m.mean, 1e-15);
  EXPECT_TRUE(std::isnan(replica_interval({1.0}).se));
}

TEST(Uncertainty, ValuesAreGivenToTheDigitsTheirErrorSupports) {
  EXPECT_EQ(format_with_error(1.99812, 0.0123), "1.998 ± 0.012");
  EXPECT_EQ(format_with_error(1.0043, 0.004), "1.004 ± 0.004");
  EXPECT_EQ(format_with_error(0.5, 0.07), "0.50 ± 0.07");
  EXPECT_EQ(format_with_error(12346.0, 250.0), "12350 ± 250");
  EXPECT_EQ(format_with_error(2.0, std::nan("")), "2 (no error estimate)");
  EXPECT_EQ(format_with_error(1.5e-7, 2e-9), "1.500e-07 ± 2.0e-09");
  // The digits column of a summary: as many significant digits as format_with_error prints.
  EXPECT_EQ(supported_digits(1.99812, 0.0123), 4);
  EXPECT_EQ(supported_digits(0.5, 0.07), 2);
  EXPECT_EQ(supported_digits(12346.0, 250.0), 4);
  EXPECT_EQ(supported_digits(1.5e-7, 2e-9), 4);
  EXPECT_EQ(supported_digits(0.6712, 0.0031), 3);
  EXPECT_EQ(supported_digits(2.0, std::nan(""), 5), 5);
  EXPECT_EQ(supported_digits(0.1, 3.0), 1);  // an error larger than the value keeps one digit
}

TEST(Uncertainty, WilsonIntervalOfAProportion) {
  // 0 of 64: [0, z^2 / (n + z^2)] with z = 1.959964 (the "rule of three" would say 3 / 64).
  const ProportionInterval none = wilson_interval(0, 64);
  EXPECT_EQ(none.fraction, 0.0);
  EXPECT_EQ(none.lo, 0.0);
  const double z2 = 1.959963984540054 * 1.959963984540054;
  EXPECT_NEAR(none.hi, z2 / (64 + z2), 1e-15);
  // 10 of 64: the score interval (Wilson 1927), evaluated independently in Python.
  const ProportionInterval ten = wilson_interval(10, 64);
  EXPECT_NEAR(ten.fraction, 0.15625, 1e-15);
  EXPECT_NEAR(ten.lo, 0.0871484233820659, 1e-13);
  EXPECT_NEAR(ten.hi, 0.2642806177254878, 1e-13);
  // Symmetric in successes and failures; all of them: upper bound 1.
  const ProportionInterval all = wilson_interval(64, 64);
  EXPECT_EQ(all.hi, 1.0);
  EXPECT_NEAR(all.lo, 1 - none.hi, 1e-15);
  EXPECT_TRUE(std::isnan(wilson_interval(1, 0).fraction));
  EXPECT_TRUE(std::isnan(wilson_interval(5, 4).lo));
}

TEST(Uncertainty, ErrorsKeepOneOrTwoDigits) {
  EXPECT_EQ(error_digits(0.0123), 2);
  EXPECT_EQ(error_digits(0.0032), 1);
  EXPECT_EQ(error_digits(7.9e-5), 1);
  EXPECT_EQ(error_digits(std::nan("")), 2);
}

TEST(Uncertainty, ConciseNotationPutsTheErrorInUnitsOfTheLastDigit) {
  EXPECT_EQ(format_concise(1.99812, 0.0123), "1.998(12)");
  EXPECT_EQ(format_concise(2.00003, 0.00004), "2.00003(4)");
  EXPECT_EQ(format_concise(0.5, 0.07), "0.50(7)");
  // No usable error, or an error of a whole unit or more: the long form, in ASCII.
  EXPECT_EQ(format_concise(2.0, std::nan("")), "2 (no error estimate)");
  EXPECT_EQ(format_concise(12346.0, 250.0), "12350 +- 250");
}

TEST(WorkPrecision, CostAtErrorInterpolatesOnTheLogScales) {
  // error = 1 / cost^2: error 1e-4 at cost 100.
  const std::vector<double> cost = {10, 1000, 100000}, err = {1e-2, 1e-6, 1e-10};
  EXPECT_NEAR(cost_at_error(err, cost, 1e-4), 100, 1e-9);
  EXPECT_DOUBLE_EQ(cost_at_error(err, cost, 1.0), 10);
  EXPECT_TRUE(std::isnan(cost_at_error(err, cost, 1e-12)));
  EXPECT_TRUE(std::isnan(cost_at_error({1e-2, NAN}, {10, 20}, 1e-3)));
}

}  // namespace
}  // namespace cwm::study
