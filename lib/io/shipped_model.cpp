#include "io/shipped_model.hpp"

#include <cstdlib>

namespace cwm::io {

std::string default_weights_path() {
  if (const char* p = std::getenv("CWM_DEFAULT_WEIGHTS")) return p;
  return std::string(CWM_SOURCE_DIR) + "/results/model/default.weights.safetensors";
}
std::string demo_inputs_path() { return std::string(CWM_SOURCE_DIR) + "/results/model/demo.inputs.safetensors"; }

}  // namespace cwm::io
