#include <cstdlib>

#include "cli/commands.hpp"

namespace cwm::cli {

// CWM_DEFAULT_WEIGHTS overrides the shipped model (tests use it to point at a scratch copy).
std::string default_weights_path() {
  if (const char* p = std::getenv("CWM_DEFAULT_WEIGHTS")) return p;
  return std::string(CWM_SOURCE_DIR) + "/results/model/default.weights.safetensors";
}
std::string demo_inputs_path() { return std::string(CWM_SOURCE_DIR) + "/results/model/demo.inputs.safetensors"; }

}  // namespace cwm::cli
