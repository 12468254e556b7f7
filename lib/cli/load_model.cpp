#include "cli/load_model.hpp"

#include "cli/commands.hpp"
#include "io/text_file.hpp"
#include "model/model_io.hpp"

namespace cwm::cli {

CliModel load_cli_model(const std::string& weights_option, const std::string& config_option) {
  const std::string weights = weights_option.empty() ? default_weights_path() : weights_option;
  const std::string config_text = config_option.empty() ? std::string() : read_text_file(config_option);
  return {weights, load_world_model(weights, config_text)};
}

}  // namespace cwm::cli
