// Named schemes with their default sub-step variants.
//
//   seed          B/2 R B/2 A/2 O A/2 B/2               the reference step (REFERENCE.md 4), with the
//                                                       reference variants: 1.5 h of kick per step
//   BAOAB         B/2 R/2 A/2 O A/2 R/2 B/2             Leimkuhler-Matthews BAOAB
//   ABOBA         A/2 B/2 R/2 O R/2 B/2 A/2
//   OBABO         O/2 B/2 R/2 A R/2 B/2 O/2
//   BABO          B/2 R/2 A R/2 B/2 O                   velocity Verlet, then a full thermostat
//   BAOAB-strang  B/4 R/2 B/4 A/2 O A/2 B/4 R/2 B/4     each half kick Strang-split around the rotation
//   VV            B/2 R/2 A R/2 B/2                     velocity Verlet (no thermostat)
//
// The curl rotation R is part of every momentum update (next to each half kick), so that each
// preset integrates the full momentum equation and is palindromic, hence second order for
// symmetric sub-steps. Where a kick or rotation of one step is followed by the same sub-step
// of the next at an unchanged position, the stepper reuses the field evaluation, so BAOAB,
// BABO, VV and BAOAB-strang cost one force and one curl evaluation per step.
//
// Default variants: `seed` uses the reference's (rotation boris-reference, drift seed, kick
// squashed, metric factors reference), every other preset the exact ones (rotation cayley,
// drift geodesic, kick squashed, metric factors exact). Any of them can be overridden.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "integrators/schemes/scheme.hpp"
#include "integrators/schemes/stepper.hpp"
#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/kick.hpp"
#include "integrators/substeps/metric.hpp"
#include "integrators/substeps/rotation.hpp"

namespace cwm {

struct SchemeVariants {
  RotationVariant rotation = RotationVariant::Cayley;
  DriftVariant drift = DriftVariant::Geodesic;
  KickVariant kick = KickVariant::Squashed;
  MetricFactors factors = MetricFactors::Exact;
};

// The reference's variants (the seed preset) and the exact ones (every other preset).
SchemeVariants reference_variants();
SchemeVariants exact_variants();

struct SchemePreset {
  std::string name;
  std::string text;         // in the grammar of scheme.hpp
  std::string description;
  SchemeVariants variants;  // defaults
  Scheme scheme() const;    // parsed, named after the preset
};

const std::vector<SchemePreset>& scheme_presets();
const SchemePreset* find_preset(const std::string& name);

// A scheme by preset name or, failing that, by the grammar. The error for a string that is
// neither names the known presets and the fault of the grammar.
struct ResolvedScheme {
  Scheme scheme;
  SchemeVariants variants;  // the preset's defaults, exact_variants() for a grammar string
  bool is_preset = false;
};
ResolvedScheme resolve_scheme(const std::string& name_or_text);

// Sets the variant members of StepParams (rotation, drift, kick, metric factors).
inline void apply_variants(StepParams& p, const SchemeVariants& v) {
  p.rotation = v.rotation;
  p.drift = v.drift;
  p.kick = v.kick;
  p.factors = v.factors;
}

}  // namespace cwm
