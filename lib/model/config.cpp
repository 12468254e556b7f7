#include "model/config.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/types.hpp"
#include "io/json_excerpt.hpp"

namespace cwm {

using nlohmann::json;

namespace {

std::string number_text(double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

[[noreturn]] void fail(const std::string& key, const std::string& problem) {
  throw InputError("config: \"" + key + "\" " + problem);
}

// An integer field must be a JSON integer: 3.5, and also 3.0, are rejected, because a float in
// an integer slot usually means the wrong field was filled in.
int get_int(const json& v, const std::string& key, int min) {
  const std::string rule = "must be an integer >= " + std::to_string(min);
  int64_t x = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(std::numeric_limits<int>::max())) fail(key, rule + " that fits in an int");
    x = static_cast<int64_t>(u);
  } else if (v.is_number_integer()) {
    x = v.get<int64_t>();
  } else {
    fail(key, rule + " (got " + io::json_excerpt(v) + ")");
  }
  if (x < min || x > std::numeric_limits<int>::max()) fail(key, rule + " (got " + std::to_string(x) + ")");
  return static_cast<int>(x);
}

// Any JSON number (1 as well as 1.0), finite. JSON text cannot spell NaN or infinity, but a
// json value built in code can hold them.
double get_double(const json& v, const std::string& key) {
  if (!v.is_number()) fail(key, "must be a number (got " + io::json_excerpt(v) + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(key, "must be finite (got " + number_text(x) + ")");
  return x;
}

bool get_bool(const json& v, const std::string& key) {
  if (!v.is_boolean()) fail(key, "must be a boolean (got " + io::json_excerpt(v) + ")");
  return v.get<bool>();
}

// One table drives parsing and writing, so the two cannot disagree about the field set.
struct Field {
  const char* key;
  enum Kind { Int, Double, Bool } kind;
  int ModelConfig::* i = nullptr;
  double ModelConfig::* d = nullptr;
  bool ModelConfig::* b = nullptr;
};

const Field kFields[] = {
    {"latent_dim", Field::Int, &ModelConfig::latent_dim},
    {"action_dim", Field::Int, &ModelConfig::action_dim},
    {"num_charts", Field::Int, &ModelConfig::num_charts},
    {"d_model", Field::Int, &ModelConfig::d_model},
    {"dt", Field::Double, nullptr, &ModelConfig::dt},
    {"gamma_friction", Field::Double, nullptr, &ModelConfig::gamma_friction},
    {"T_c", Field::Double, nullptr, &ModelConfig::T_c},
    {"alpha_potential", Field::Double, nullptr, &ModelConfig::alpha_potential},
    {"beta_curl", Field::Double, nullptr, &ModelConfig::beta_curl},
    {"gamma_risk", Field::Double, nullptr, &ModelConfig::gamma_risk},
    {"use_boris", Field::Bool, nullptr, nullptr, &ModelConfig::use_boris},
    {"use_jump", Field::Bool, nullptr, nullptr, &ModelConfig::use_jump},
    {"n_refine_steps", Field::Int, &ModelConfig::n_refine_steps},
    {"jump_beta", Field::Double, nullptr, &ModelConfig::jump_beta},
    {"min_length", Field::Double, nullptr, &ModelConfig::min_length},
    {"control_dim", Field::Int, &ModelConfig::control_dim},
    {"risk_metric_alpha", Field::Double, nullptr, &ModelConfig::risk_metric_alpha},
};

const Field* find_field(const std::string& key) {
  for (const Field& f : kFields)
    if (key == f.key) return &f;
  return nullptr;
}

}  // namespace

const char* reference_version_name(ReferenceVersion v) { return v == ReferenceVersion::V2 ? "49f8c782" : "ce47b52f"; }

ReferenceVersion parse_reference_version(const std::string& text, const std::string& what) {
  if (text == "v1" || text == "ce47b52f") return ReferenceVersion::V1;
  if (text == "v2" || text == "49f8c782") return ReferenceVersion::V2;
  throw InputError(what + ": unknown reference version \"" + text + "\" (expected ce47b52f or 49f8c782)");
}

ModelConfig parse_config(const json& j) {
  if (!j.is_object()) throw InputError("config: must be a JSON object (got " + std::string(j.type_name()) + ")");
  ModelConfig c;
  for (const auto& [key, value] : j.items()) {
    const Field* f = find_field(key);
    if (!f) throw InputError("config: unknown key " + json(key).dump(-1, ' ', false, json::error_handler_t::replace));
    switch (f->kind) {
      case Field::Int: c.*(f->i) = get_int(value, key, 1); break;  // every integer is a count
      case Field::Double: c.*(f->d) = get_double(value, key); break;
      case Field::Bool: c.*(f->b) = get_bool(value, key); break;
    }
  }
  if (!(c.dt > 0)) fail("dt", "must be > 0 (got " + number_text(c.dt) + ")");
  if (!(c.T_c >= 0)) fail("T_c", "must be >= 0 (got " + number_text(c.T_c) + ")");
  if (!(c.min_length >= 0)) fail("min_length", "must be >= 0 (got " + number_text(c.min_length) + ")");
  if (!(c.risk_metric_alpha >= 0)) fail("risk_metric_alpha", "must be >= 0 (got " + number_text(c.risk_metric_alpha) + ")");
  if (j.contains("control_dim")) c.version = ReferenceVersion::V2;
  return c;
}

ModelConfig parse_config_text(const std::string& json_text, const std::string& what) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {
    throw InputError(what + ": config is not valid JSON: " + e.what());
  }
  try {
    return parse_config(j);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

json to_json(const ModelConfig& c) {
  json j = json::object();
  for (const Field& f : kFields) {
    const std::string key = f.key;
    if (key == "control_dim") {
      if (c.v2()) j[f.key] = c.action_width();
      continue;
    }
    if (key == "risk_metric_alpha" && c.risk_metric_alpha == 0) continue;
    switch (f.kind) {
      case Field::Int: j[f.key] = c.*(f.i); break;
      case Field::Double: j[f.key] = c.*(f.d); break;
      case Field::Bool: j[f.key] = c.*(f.b); break;
    }
  }
  return j;
}

std::string to_json_text(const ModelConfig& c) { return to_json(c).dump(); }

}  // namespace cwm
