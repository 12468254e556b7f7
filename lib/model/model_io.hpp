// World-model weights <-> safetensors state dicts under the PyTorch names, the configuration in
// `__metadata__.config`, fresh initialisation with the reference's distributions, and scalar casts.
#pragma once
#include <cstdint>
#include <string>

#include "io/safetensors.hpp"
#include "model/params.hpp"
#include "model/world_model.hpp"

namespace cwm {

// The configuration stored in a weights file's __metadata__.config (InputError if absent/invalid).
ModelConfig config_from_metadata(const io::File& f, const std::string& what);

// Reads every tensor the configuration needs; every missing, unexpected or mis-shaped tensor is
// reported in one InputError (one line, problems separated by "; "). F32 and F64 both load.
WorldModelParams<double> params_from_state_dict(const io::File& f, const ModelConfig& c, const std::string& what);

// The state dict (F64, or F32 when `f32`) with the config in __metadata__.config.
io::File state_dict(WorldModelParams<double>& w, const ModelConfig& c, bool f32 = false);

// Fresh parameters with the reference's initial distributions (REFERENCE.md 5), every draw from
// Philox keyed by `seed` and the tensor's position in the state dict.
WorldModelParams<double> init_params(const ModelConfig& c, uint64_t seed);

// Loads weights + config (config from `config_override` when non-empty, else from metadata).
WorldModel<double> load_world_model(const std::string& path, const std::string& config_override = "");

int64_t parameter_count(WorldModelParams<double>& w, const ModelConfig& c, bool trainable_only = true);

template <class To, class From>
WorldModelParams<To> cast_params(const WorldModelParams<From>& src, const ModelConfig& c) {
  std::vector<Mat<From>*> from;
  WorldModelParams<From> copy = src;
  visit_params<From>(copy, c, [&](const std::string&, Mat<From>& m, const std::vector<int64_t>&, ParamRole) {
    from.push_back(&m);
  });
  WorldModelParams<To> out;
  size_t i = 0;
  visit_params<To>(out, c, [&](const std::string&, Mat<To>& m, const std::vector<int64_t>&, ParamRole) {
    m = cast<To>(*from[i++]);
  });
  return out;
}

}  // namespace cwm
