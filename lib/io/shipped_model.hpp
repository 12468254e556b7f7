// Where the shipped default model and its demo input live (results/model/ in the source tree):
// one definition for the CLI and the studies.
#pragma once
#include <string>

namespace cwm::io {

// $CWM_DEFAULT_WEIGHTS if set (tests point it at a scratch copy), else the shipped weights.
std::string default_weights_path();
std::string demo_inputs_path();

}  // namespace cwm::io
