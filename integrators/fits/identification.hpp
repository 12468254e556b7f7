// Parameter identification: recover gamma, alpha, beta_curl and the kick weight from observed
// positions by least squares over whole rollouts,
//
//   min  (1 / (S B D)) sum_{t, b, d} (z_model(t; theta)_{b,d} - z_obs(t)_{b,d})^2,
//
// where z_model comes from the Jet-templated integrator of identification_model.hpp started at the
// known (z0, p0). Ceres differentiates the rollout in forward mode (DynamicAutoDiffCostFunction
// with one Jet<double, 4> pass for the four scalar parameter blocks); parameters that are not
// fitted are constant blocks held at their given values. Levenberg-Marquardt with DENSE_QR: the
// Jacobian is S B D x (at most) 4 and dense, so QR on it is cheapest and most accurate.
//
// Standard errors come from ceres::Covariance: cov(theta) = sigma^2 (J_e^T J_e)^-1 with sigma^2
// estimated from the final residuals (sum e^2 / (n - k)); a rank-deficient Jacobian (parameters
// that the data cannot tell apart, e.g. alpha and the kick weight without a known force term)
// is reported as not identifiable.
#pragma once
#include <string>
#include <vector>

#include "integrators/fits/physical_params.hpp"
#include "integrators/fits/trajectories.hpp"

namespace cwm::fits {

struct IdentifyOptions {
  std::string scheme;              // the model's scheme ("": the data's)
  std::vector<ParamId> fit = {ParamId::Gamma, ParamId::Alpha, ParamId::BetaCurl};
  PhysicalParams start;            // start values of the fitted parameters
  std::vector<ParamId> start_given;  // which entries of `start` the caller set (others: defaults below)
  int max_iterations = 200;
};

// Start values used when none is given: away from any typical truth, on purpose.
PhysicalParams default_start_values();

struct IdentifyResult {
  std::vector<ParamId> fitted;
  PhysicalParams start, estimate, truth;      // truth: as recorded in the data
  std::array<double, kNumParams> std_error{};  // NaN where not fitted or not identifiable
  bool identifiable = true;
  double initial_cost = 0, final_cost = 0;     // (1/2) mean squared position error
  double rms_position_error = 0;               // sqrt(2 final_cost)
  int iterations = 0;
  double seconds = 0;
  bool converged = false;
  std::string termination, scheme;
};

IdentifyResult identify(const Trajectories& data, const IdentifyOptions& o);

}  // namespace cwm::fits
