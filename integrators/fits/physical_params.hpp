// The physical parameters that parameter identification recovers from trajectories:
//
//   gamma        friction: the O sub-step multiplies p by exp(-gamma tau) (at T_c = 0)
//   alpha        weight of the analytic hyperbolic drive, force = alpha dU + known force
//   beta_curl    coupling of the curl rotation, T = (tau / 2) beta_curl lambda^-2 F
//   kick_weight  total kick per step, sum of the B weights: 1 for a consistent scheme, 1.5 for
//                the reference's seed step (REFERENCE.md 7.2)
#pragma once
#include <array>
#include <string>
#include <vector>

namespace cwm::fits {

enum class ParamId { Gamma = 0, Alpha = 1, BetaCurl = 2, KickWeight = 3 };
inline constexpr int kNumParams = 4;
inline constexpr std::array<ParamId, kNumParams> kAllParams = {ParamId::Gamma, ParamId::Alpha, ParamId::BetaCurl,
                                                               ParamId::KickWeight};

std::string param_name(ParamId id);  // "gamma", "alpha", "beta_curl", "kick_weight"
ParamId parse_param_name(const std::string& name);
// "gamma,alpha,beta_curl" -> ids in the order given; duplicates and unknown names are InputErrors.
std::vector<ParamId> parse_param_list(const std::string& list);

struct PhysicalParams {
  std::array<double, kNumParams> v = {1.0, 0.5, 1.0, 1.0};
  double& operator[](ParamId id) { return v[static_cast<size_t>(id)]; }
  double operator[](ParamId id) const { return v[static_cast<size_t>(id)]; }
};

// Sets values from "gamma=0.8,alpha=0.3" (keys as param_name); InputError on bad syntax or names.
void assign_params(PhysicalParams& p, const std::string& list);

}  // namespace cwm::fits
