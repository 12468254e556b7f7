#include "losses/loss_config.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/types.hpp"
#include "io/json_excerpt.hpp"

namespace cwm {

using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& key, const std::string& problem) {
  throw InputError("loss_config: \"" + key + "\" " + problem);
}

std::string number_text(double v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// One table drives parsing and writing, so the two cannot disagree about the key set.
struct Key {
  const char* name;
  double LossConfig::* d = nullptr;  // a non-negative finite weight
  int LossConfig::* i = nullptr;     // a count >= 1
  bool written_if_zero = true;       // false: an optional term, absent from to_json while its weight is 0
};

const Key kKeys[] = {
    {"w_geodesic", &LossConfig::w_geodesic},
    {"w_chart_transition", &LossConfig::w_chart_transition},
    {"w_momentum_reg", &LossConfig::w_momentum_reg},
    {"w_energy_conservation", &LossConfig::w_energy_conservation},
    {"w_screened_poisson", &LossConfig::w_screened_poisson},
    {"w_hodge", &LossConfig::w_hodge},
    {"wm_screening_kappa", &LossConfig::wm_screening_kappa},
    {"w_position", &LossConfig::w_position},
    {"w_endpoint", &LossConfig::w_endpoint},
    {"w_momentum_target", &LossConfig::w_momentum_target},
    {"w_hodge_perp", &LossConfig::w_hodge_perp},
    {"wm_diffusion_substeps", nullptr, &LossConfig::wm_diffusion_substeps},
    {"w_curl_size", &LossConfig::w_curl_size, nullptr, false},
};

double get_weight(const json& v, const std::string& key) {
  if (!v.is_number()) fail(key, "must be a number (got " + io::json_excerpt(v) + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < 0) fail(key, "must be a finite number >= 0 (got " + number_text(x) + ")");
  return x;
}

int get_count(const json& v, const std::string& key) {
  // A float in an integer slot usually means the wrong field was filled in: 4.0 is rejected too.
  if (!v.is_number_integer()) fail(key, "must be an integer >= 1 (got " + io::json_excerpt(v) + ")");
  if (v.is_number_unsigned() ? v.get<uint64_t>() > uint64_t(std::numeric_limits<int>::max())
                             : (v.get<int64_t>() < 1 || v.get<int64_t>() > std::numeric_limits<int>::max()))
    fail(key, "must be an integer >= 1 that fits in an int (got " + io::json_excerpt(v) + ")");
  const int x = static_cast<int>(v.get<int64_t>());
  if (x < 1) fail(key, "must be an integer >= 1 (got " + io::json_excerpt(v) + ")");
  return x;
}

}  // namespace

LossConfig parse_loss_config(const json& j) {
  if (!j.is_object()) throw InputError("loss_config: must be a JSON object (got " + std::string(j.type_name()) + ")");
  LossConfig c;
  for (const auto& [key, value] : j.items()) {
    const Key* k = nullptr;
    for (const Key& cand : kKeys)
      if (key == cand.name) k = &cand;
    if (!k) throw InputError("loss_config: unknown key " + json(key).dump(-1, ' ', false, json::error_handler_t::replace));
    if (k->d) c.*(k->d) = get_weight(value, key);
    else c.*(k->i) = get_count(value, key);
  }
  return c;
}

LossConfig parse_loss_config_text(const std::string& json_text, const std::string& what) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {
    throw InputError(what + ": loss config is not valid JSON: " + e.what());
  }
  try {
    return parse_loss_config(j);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

json to_json(const LossConfig& c) {
  json j = json::object();
  for (const Key& k : kKeys) {
    if (k.d && !k.written_if_zero && c.*(k.d) == 0) continue;
    if (k.d) j[k.name] = c.*(k.d);
    else j[k.name] = c.*(k.i);
  }
  return j;
}

std::string to_json_text(const LossConfig& c) { return to_json(c).dump(); }

}  // namespace cwm
