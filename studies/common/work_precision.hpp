// Work-precision points (error against cost, as DiffEqDevTools' WorkPrecisionSet draws them) and
// the cost a scheme needs for a given error.
#pragma once
#include <vector>

namespace cwm::study {

// The cost at which the error first falls to `target`, interpolated linearly in log error and
// log cost between the two points that bracket it, walking from the cheapest point. NaN when no
// point reaches the target; the first point's cost when it already does. Points with a
// non-finite or non-positive error or cost are skipped.
double cost_at_error(const std::vector<double>& errors, const std::vector<double>& costs, double target);

}  // namespace cwm::study
