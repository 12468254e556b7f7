#include "common/training_data.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <vector>

#include "data/teacher.hpp"
#include "integrators/fields/field_spec.hpp"
#include "io/safetensors.hpp"
#include "model/model_io.hpp"
#include "train/checkpoint.hpp"

namespace cwm::study {

namespace {

const std::string& metadata(const io::File& f, const std::string& key, const std::string& what) {
  const auto it = f.metadata.find(key);
  if (it == f.metadata.end())
    throw InputError(what + ": no __metadata__." + key + " (not a model trained by `cwm train` on `cwm make-data` data)");
  return it->second;
}

nlohmann::json parse_json(const std::string& text, const std::string& what) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) throw InputError(what + " is not a JSON object");
  return j;
}

// The inverse of the options JSON data::generate_teacher_data records: every key it writes is
// required, so an option added there cannot be silently left at its default here.
data::TeacherOptions teacher_options(const nlohmann::json& j, const std::string& what) {
  data::TeacherOptions o;
  auto get = [&](const char* key, auto& member) {
    if (!j.contains(key)) throw InputError(what + " has no \"" + key + "\"");
    try {
      j.at(key).get_to(member);
    } catch (const nlohmann::json::exception&) {
      throw InputError(what + ": \"" + key + "\" has the wrong type");
    }
  };
  get("sequences", o.sequences), get("length", o.length), get("seed", o.seed), get("substeps", o.substeps);
  get("center_radius", o.center_radius), get("start_spread", o.start_spread);
  get("velocity_scale", o.velocity_scale), get("control_gain", o.control_gain);
  get("action_correlation", o.action_correlation), get("jump_probability", o.jump_probability);
  get("router_temperature", o.router_temperature);
  if (j.contains("noise_seed")) {
    std::uint64_t n = 0;
    get("noise_seed", n);
    o.noise_seed = n;
  }
  for (const auto& [key, value] : j.items()) {
    static const std::vector<std::string> known = {"sequences",      "length",       "seed",
                                                   "substeps",       "center_radius", "start_spread",
                                                   "velocity_scale", "control_gain", "action_correlation",
                                                   "jump_probability", "router_temperature", "noise_seed"};
    if (std::find(known.begin(), known.end(), key) == known.end())
      throw InputError(what + ": unknown option \"" + key + "\"");
  }
  return o;
}

}  // namespace

RegeneratedData regenerate_training_data(const std::filesystem::path& weights) {
  const std::string what = weights.string();
  const io::File f = io::read(what);
  RegeneratedData r;
  r.config = config_from_metadata(f, what);
  const std::string& spec = metadata(f, "data_teacher_spec", what);
  const data::TeacherOptions o =
      teacher_options(parse_json(metadata(f, "data_teacher_options", what), what + " data_teacher_options"),
                      what + " data_teacher_options");
  const nlohmann::json training = parse_json(metadata(f, "training", what), what + " training");
  if (!training.contains("data_fingerprint") || !training["data_fingerprint"].is_string())
    throw InputError(what + ": __metadata__.training has no data_fingerprint");
  r.recorded_fingerprint = training["data_fingerprint"].get<std::string>();
  r.teacher = fields::make_field<double>(spec, r.config.latent_dim);
  r.step = data::step_params_of(r.config);
  r.data = data::generate_teacher_data(*r.teacher, r.config, r.step, o);
  r.fingerprint = train::dataset_fingerprint(r.data);
  return r;
}

}  // namespace cwm::study
