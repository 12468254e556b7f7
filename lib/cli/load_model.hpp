// The world model a subcommand runs on: --weights (default: the shipped model) with the
// configuration of --config when one is given, else the one in the weights' metadata.
#pragma once
#include <string>

#include "model/world_model.hpp"

namespace cwm::cli {

struct CliModel {
  std::string weights;       // the weights file actually read
  WorldModel<double> model;
};

CliModel load_cli_model(const std::string& weights_option, const std::string& config_option);

}  // namespace cwm::cli
