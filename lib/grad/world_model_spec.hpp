// The learned world model as the field `world-model` of the field-spec registry (field_spec.hpp).
//
//   world-model[:weights=FILE][,chart=K][,action=X][,force=direct|exact][,version=V]
//     weights  the safetensors weights with __metadata__.config; default: the path given to
//              install_world_model_field (the CLI's --weights). With neither, making the field
//              is an InputError saying that it needs weights.
//     chart    fixed chart weights rw: one-hot on chart K in [0, num_charts); default: uniform 1/K
//     action   the fixed action (A components in ce47b52f, C in 49f8c782), the same value in
//              every component; default 0
//     force    direct (default): the potential net's force heads, what the reference integrates
//              (not the gradient of phi, REFERENCE.md 7.6); exact: exact_force_terms' force, the
//              gradient of phi = Phi_eff (REFERENCE-v2.md 3), by the heads' reverse passes, so the
//              field is conservative (double only)
//     version  the reference version the weights must be (ce47b52f or 49f8c782); default: the one
//              given to install_world_model_field (the CLI's --reference-version), else detected
//
// The field's dimension is the model's latent_dim; asking for another dimension is an
// InputError. The field owns its model, so it can be summed with analytic fields like any other
// ("world-model+harmonic:omega=0.5").
#pragma once
#include <string>

namespace cwm::fields {

// Registers (or re-registers, replacing the fallback path) the `world-model` factory for the
// scalar type T (double and float are instantiated). Not thread-safe: call at start-up.
template <class T>
void install_world_model_field(const std::string& default_weights = "", const std::string& default_version = "");

// The latent dimension stored in a weights file's configuration (InputError if unreadable).
int world_model_latent_dim(const std::string& weights_path);

// Whether a field spec names the world model in one of its terms.
bool spec_uses_world_model(const std::string& spec);

}  // namespace cwm::fields
