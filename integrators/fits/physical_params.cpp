// Names and parsing of the identified parameters (physical_params.hpp).
#include "integrators/fits/physical_params.hpp"

#include <charconv>
#include <cmath>

#include "core/types.hpp"

namespace cwm::fits {
namespace {
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t k = 0; k <= s.size(); ++k)
    if (k == s.size() || s[k] == ',') {
      out.push_back(s.substr(start, k - start));
      start = k + 1;
    }
  return out;
}
}  // namespace

std::string param_name(ParamId id) {
  switch (id) {
    case ParamId::Gamma: return "gamma";
    case ParamId::Alpha: return "alpha";
    case ParamId::BetaCurl: return "beta_curl";
    case ParamId::KickWeight: return "kick_weight";
  }
  return "?";
}

ParamId parse_param_name(const std::string& name) {
  for (ParamId id : kAllParams)
    if (param_name(id) == name) return id;
  throw InputError("unknown parameter '" + name + "' (known: gamma, alpha, beta_curl, kick_weight)");
}

std::vector<ParamId> parse_param_list(const std::string& list) {
  std::vector<ParamId> ids;
  for (const std::string& n : split_commas(list)) {
    if (n.empty()) throw InputError("parameter list '" + list + "' has an empty entry");
    const ParamId id = parse_param_name(n);
    for (ParamId seen : ids)
      if (seen == id) throw InputError("parameter list '" + list + "' names '" + n + "' twice");
    ids.push_back(id);
  }
  return ids;
}

void assign_params(PhysicalParams& p, const std::string& list) {
  if (list.empty()) return;
  for (const std::string& item : split_commas(list)) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw InputError("parameter value '" + item + "' is not of the form name=value");
    const ParamId id = parse_param_name(item.substr(0, eq));
    const std::string v = item.substr(eq + 1);
    double x = 0;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
    if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size() || !std::isfinite(x))
      throw InputError("parameter " + param_name(id) + "='" + v + "' is not a finite number");
    p[id] = x;
  }
}

}  // namespace cwm::fits
