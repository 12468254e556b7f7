// cwm info: configuration, tensor list and parameter count of a weights file.
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "model/model_io.hpp"

namespace cwm::cli {

namespace {
std::function<int()> add_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* s = app.add_subcommand("info", "Show a weights file's configuration, tensors and parameter count");
  s->add_option("weights", *path, "weights file")->required();
  return [path] {
    const io::File f = io::read(*path);
    const ModelConfig c = config_from_metadata(f, *path);
    WorldModelParams<double> w = params_from_state_dict(f, c, *path);
    std::cout << "config: " << to_json(c).dump() << "\n";
    for (const auto& [name, t] : f.tensors)
      std::cout << "  " << name << "  " << io::dtype_name(t.dtype) << " " << io::shape_string(t.shape) << "\n";
    std::cout << "tensors: " << f.tensors.size() << "\nparameters: " << parameter_count(w, c, true)
              << " trainable (" << parameter_count(w, c, false) << " including buffers and indices)\n";
    return 0;
  };
}

const bool registered = register_command(120, add_info);
}  // namespace

}  // namespace cwm::cli
