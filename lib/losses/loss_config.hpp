// The loss weights of Phase 2 (rollout and geodesic-diffusion modes), under the names of the
// golden files' __metadata__.loss_config, plus the optional curl-size penalty w_curl_size. Parsing rejects unknown keys, wrong types and invalid
// values with a one-line cwm::InputError naming the key; missing keys keep the defaults below
// (the reference's, which are also the golden files' values).
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace cwm {

struct LossConfig {
  // Rollout mode (REFERENCE.md 6).
  double w_geodesic = 1.0;
  double w_chart_transition = 0.5;  // also weights the chart CE of the diffusion mode
  double w_momentum_reg = 0.01;
  double w_energy_conservation = 0.01;  // also weights var_s(E) of the diffusion mode
  double w_screened_poisson = 0.01;
  double w_hodge = 0.01;
  double wm_screening_kappa = 1.0;
  // Geodesic-diffusion mode.
  double w_position = 1.0;
  double w_endpoint = 2.0;
  double w_momentum_target = 0.1;
  double w_hodge_perp = 0.01;
  int wm_diffusion_substeps = 4;  // N' >= 1
  // Not the reference's: the curl-size penalty of the rollout mode (loss_terms/curl_size.hpp), off
  // by default. to_json writes it only when it is non-zero, so the reference's key set (the
  // golden files', the shipped weights' __metadata__) is unchanged when it is off.
  double w_curl_size = 0.0;
};

LossConfig parse_loss_config(const nlohmann::json& j);
LossConfig parse_loss_config_text(const std::string& json_text, const std::string& what);
nlohmann::json to_json(const LossConfig& c);
std::string to_json_text(const LossConfig& c);

}  // namespace cwm
