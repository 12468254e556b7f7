// Numbers with their uncertainty: a mean with a Student-t confidence interval from independent
// replicas, and the text of a value printed only to the digits its standard error supports.
#pragma once
#include <string>
#include <vector>

namespace cwm::study {

struct MeanInterval {
  double mean = 0, se = 0;  // mean over the replicas and its standard error
  double lo = 0, hi = 0;    // mean -+ t_{level, n-1} se (NaN with fewer than two replicas)
  std::size_t n = 0;
};

// The mean of independent replicas with its two-sided `level` (e.g. 0.95) Student-t interval.
MeanInterval replica_interval(const std::vector<double>& values, double level = 0.95);

// The Wilson score interval of a binomial proportion: `successes` of `trials` at two-sided
// `level` (e.g. 0.95). Unlike the normal approximation it stays inside [0, 1] and is not empty at
// 0 or n successes (0 of 64 at 95 %: [0, 0.057]), which is where the CFL fractions live.
struct ProportionInterval {
  double fraction = 0, lo = 0, hi = 0;  // NaN with no trials
  long successes = 0, trials = 0;
};
ProportionInterval wilson_interval(long successes, long trials, double level = 0.95);

// "1.998 ± 0.012": the standard error rounded to two significant digits when its first digit is
// 1 or 2, else one, and the value to the same decimal place. Without a usable error (NaN, 0,
// infinite) the value is given to `fallback_digits` significant digits, followed by " (no error
// estimate)".
std::string format_with_error(double value, double se, int fallback_digits = 3);

// The same in the concise notation of tables, ASCII only: "1.998(12)" (the error in units of
// the value's last digit). Values whose error rounds to a whole number or coarser, and values
// without a usable error, fall back to format_with_error's text with "+-" for the sign.
std::string format_concise(double value, double se, int fallback_digits = 3);

// The significant digits of `value` that its standard error supports, as format_with_error
// rounds them (the summary's digits column): 0.6712 with se 0.0031 -> 3 ("0.671"). `fallback`
// without a usable error; at least 1, at most 17.
int supported_digits(double value, double se, int fallback = 3);

// The significant digits a standard error itself is printed with (format_with_error's rule):
// two when its first digit is 1 or 2, else one; 2 without a usable error.
int error_digits(double se);

// A value to `digits` significant digits ("1.23e-05", "0.0123"), "nan"/"inf" spelled out.
std::string format_significant(double value, int digits = 3);

}  // namespace cwm::study
