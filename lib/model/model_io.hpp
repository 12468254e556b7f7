// World-model weights <-> safetensors state dicts under the PyTorch names, the configuration in
// `__metadata__.config`, fresh initialisation with the reference's distributions, and scalar casts.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "io/safetensors.hpp"
#include "model/params.hpp"
#include "model/world_model.hpp"

namespace cwm {

// The configuration stored in a weights file's __metadata__.config (InputError if absent/invalid),
// with its reference version resolved by resolve_reference_version (no flag).
ModelConfig config_from_metadata(const io::File& f, const std::string& what);

// Sets c.version from the state dict: control_net.* => ce47b52f (V1), none => 49f8c782 (V2, with
// or without control_lift.*). Every other statement of the version must agree, else one-line
// InputError: the config (a `control_dim` key is V2's), the metadata's `reference_version`, and
// `flag` (--reference-version). Also checks that a V2 control_dim matches the lift's shape.
void resolve_reference_version(const io::File& f, ModelConfig& c, std::optional<ReferenceVersion> flag,
                               const std::string& what);

// Reads every tensor the configuration needs; every missing, unexpected or mis-shaped tensor is
// reported in one InputError (one line, problems separated by "; "). F32 and F64 both load.
WorldModelParams<double> params_from_state_dict(const io::File& f, const ModelConfig& c, const std::string& what);

// The state dict (F64, or F32 when `f32`) with the config in __metadata__.config and the version
// in __metadata__.reference_version.
io::File state_dict(WorldModelParams<double>& w, const ModelConfig& c, bool f32 = false);

// Fresh parameters with the reference's initial distributions (REFERENCE.md 5), every draw from
// Philox keyed by `seed` and the tensor's position in the state dict.
WorldModelParams<double> init_params(const ModelConfig& c, uint64_t seed);

// Loads weights + config (config from `config_override` when non-empty, else from metadata), the
// version resolved against `version` when given.
WorldModel<double> load_world_model(const std::string& path, const std::string& config_override = "",
                                    std::optional<ReferenceVersion> version = std::nullopt);
// The same from a state dict already in memory (the Python module's cwm.Model); `what` names it
// in messages.
WorldModel<double> world_model_from_file(const io::File& f, const std::string& config_override = "",
                                         std::optional<ReferenceVersion> version = std::nullopt,
                                         const std::string& what = "state dict");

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
