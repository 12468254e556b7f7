// The preset table (presets.hpp).
#include "integrators/schemes/presets.hpp"

#include <cctype>

#include "core/types.hpp"

namespace cwm {

SchemeVariants reference_variants() {
  return {RotationVariant::BorisReference, DriftVariant::Seed, KickVariant::Squashed, MetricFactors::Reference};
}
SchemeVariants exact_variants() { return {}; }

Scheme SchemePreset::scheme() const {
  Scheme s = parse_scheme(text);
  s.name = name;
  return s;
}

const std::vector<SchemePreset>& scheme_presets() {
  static const std::vector<SchemePreset> p = {
      {"seed", "B/2 R B/2 A/2 O A/2 B/2", "the reference step (REFERENCE.md 4), reference variants",
       reference_variants()},
      {"BAOAB", "B/2 R/2 A/2 O A/2 R/2 B/2", "Leimkuhler-Matthews BAOAB", exact_variants()},
      {"ABOBA", "A/2 B/2 R/2 O R/2 B/2 A/2", "ABOBA", exact_variants()},
      {"OBABO", "O/2 B/2 R/2 A R/2 B/2 O/2", "OBABO", exact_variants()},
      {"BABO", "B/2 R/2 A R/2 B/2 O", "velocity Verlet, then a full thermostat", exact_variants()},
      {"BAOAB-strang", "B/4 R/2 B/4 A/2 O A/2 B/4 R/2 B/4", "BAOAB, each half kick Strang-split around R",
       exact_variants()},
      {"VV", "B/2 R/2 A R/2 B/2", "velocity Verlet (no thermostat)", exact_variants()},
  };
  return p;
}

const SchemePreset* find_preset(const std::string& name) {
  for (const SchemePreset& p : scheme_presets())
    if (p.name == name) return &p;
  return nullptr;
}

ResolvedScheme resolve_scheme(const std::string& s) {
  if (const SchemePreset* p = find_preset(s)) return {p->scheme(), p->variants, true};
  // A word without spaces that is not a preset is most likely a misspelt preset name.
  bool word = !s.empty();
  for (const char c : s) word = word && (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_');
  try {
    return {parse_scheme(s), exact_variants(), false};
  } catch (const InputError& e) {
    if (!word) throw;
    std::string known;
    for (const SchemePreset& p : scheme_presets()) {
      if (!known.empty()) known += ", ";
      known += p.name;
    }
    throw InputError(std::string(e.what()) + " (nor is it a preset: " + known + ")");
  }
}

}  // namespace cwm
