// Access to the golden vectors in ../shared/golden and the comparison rule of its README:
// |mine - golden| <= tol * max(1, |golden|) element by element.
#pragma once
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/safetensors.hpp"
#include "model/model_io.hpp"

namespace cwm::test {

inline const std::vector<std::string>& golden_cases() {
  static const std::vector<std::string> c = {"tiny", "default", "plain", "boundary"};
  return c;
}

struct Golden {
  std::string name;
  io::File weights, io;
  ModelConfig config;

  explicit Golden(const std::string& n)
      : name(n),
        weights(io::read(std::string(CWM_GOLDEN_DIR) + "/" + n + ".weights.safetensors")),
        io(io::read(std::string(CWM_GOLDEN_DIR) + "/" + n + ".io.safetensors")),
        config(config_from_metadata(weights, n)) {}

  WorldModel<double> model() const { return WorldModel<double>(config, params_from_state_dict(weights, config, name)); }

  // A tensor of the io file as rows x cols (rows = first dimension).
  Mat<double> get(const std::string& t) const {
    const io::Tensor& x = io.at(t);
    return io::as_matrix(x, t, x.shape);
  }
  std::vector<int64_t> shape(const std::string& t) const { return io.at(t).shape; }
};

// Asserts every element of `mine` (any layout with the same element count and order) is within
// tol * max(1, |golden|) of the golden tensor; reports the worst element.
inline ::testing::AssertionResult close_to_golden(const Mat<double>& mine, const Golden& g, const std::string& name,
                                                  double tol = 1e-10) {
  const std::vector<double> ref = g.io.at(name).to_doubles();
  if (static_cast<size_t>(mine.size()) != ref.size())
    return ::testing::AssertionFailure() << g.name << " " << name << ": size " << mine.size() << " vs golden " << ref.size();
  double worst = 0;
  size_t at = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double err = std::abs(mine.data()[i] - ref[i]) / std::max(1.0, std::abs(ref[i]));
    if (!(err <= worst)) worst = err, at = i;  // NaN counts as worst
  }
  if (worst <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << g.name << " " << name << ": worst relative error " << worst << " at " << at
                                       << " (mine " << mine.data()[at] << ", golden " << ref[at] << ")";
}

}  // namespace cwm::test
