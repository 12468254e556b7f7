// Command-line scheme selection (scheme_options.hpp).
#include "common/scheme_options.hpp"

#include "core/types.hpp"
#include "integrators/schemes/scheme.hpp"
#include "integrators/substeps/variant_names.hpp"

namespace cwm::study {

void add_variant_overrides(CLI::App& app, SchemeOptions& o) {
  app.add_option("--rotation", o.rotation, "R variant for every scheme: " + variant_names<RotationVariant>());
  app.add_option("--drift", o.drift, "A variant for every scheme: " + variant_names<DriftVariant>());
  app.add_option("--kick", o.kick, "B variant for every scheme: " + variant_names<KickVariant>());
  app.add_option("--metric-factors", o.factors, "metric factors for every scheme: " + variant_names<MetricFactors>());
}

void add_scheme_options(CLI::App& app, SchemeOptions& o) {
  app.add_option("--scheme", o.schemes,
                 "run on this scheme instead of the study's own list (repeatable): a preset name or a scheme "
                 "string, see `cwm schemes`");
  add_variant_overrides(app, o);
}

std::vector<ComparedScheme> resolve_schemes(const SchemeOptions& o) {
  std::vector<ComparedScheme> out;
  for (const std::string& text : o.schemes) {
    const ResolvedScheme r = resolve_scheme(text);
    ComparedScheme c{text, r.scheme, r.variants};
    if (!o.rotation.empty()) c.variants.rotation = parse_rotation_variant(o.rotation);
    if (!o.drift.empty()) c.variants.drift = parse_drift_variant(o.drift);
    if (!o.kick.empty()) c.variants.kick = parse_kick_variant(o.kick);
    if (!o.factors.empty()) c.variants.factors = parse_metric_factors(o.factors);
    for (const ComparedScheme& prev : out)
      if (prev.label == text) throw InputError("scheme '" + text + "' is given twice");
    out.push_back(c);
  }
  return out;
}

nlohmann::json schemes_json(const std::vector<ComparedScheme>& schemes) {
  nlohmann::json a = nlohmann::json::array();
  for (const ComparedScheme& c : schemes)
    a.push_back({{"label", c.label},
                 {"scheme", scheme_text(c.scheme)},
                 {"rotation", to_string(c.variants.rotation)},
                 {"drift", to_string(c.variants.drift)},
                 {"kick", to_string(c.variants.kick)},
                 {"factors", to_string(c.variants.factors)}});
  return a;
}

}  // namespace cwm::study
