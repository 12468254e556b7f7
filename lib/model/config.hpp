// The world model's constructor arguments (the names of golden/README.md), parsed and validated.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace cwm {

struct ModelConfig {
  int latent_dim = 16;       // D
  int action_dim = 6;        // A
  int num_charts = 8;        // K
  int d_model = 128;         // d
  double dt = 0.01;          // h
  double gamma_friction = 1.0;
  double T_c = 0.1;
  double alpha_potential = 0.5;
  double beta_curl = 0.1;
  double gamma_risk = 0.01;
  bool use_boris = true;
  bool use_jump = true;
  int n_refine_steps = 3;    // N
  double jump_beta = 1.0;
  double min_length = 0.03;
};

// Parses a JSON object; unknown keys, wrong types and invalid values (dt > 0, dimensions >= 1,
// T_c >= 0, min_length >= 0, n_refine_steps >= 1, finite numbers) throw cwm::InputError whose
// message names the field. Missing keys take the defaults above.
ModelConfig parse_config(const nlohmann::json& j);
ModelConfig parse_config_text(const std::string& json_text, const std::string& what);
nlohmann::json to_json(const ModelConfig& c);
std::string to_json_text(const ModelConfig& c);

}  // namespace cwm
