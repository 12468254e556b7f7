// The schemes a user names on the command line, for `cwm compare` and every study that sweeps
// schemes: each a preset name or a scheme string (`cwm schemes`), with the variant overrides that
// `cwm simulate` takes (--rotation, --drift, --kick, --metric-factors) applied to every one.
#pragma once
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "integrators/schemes/presets.hpp"

namespace cwm::study {

struct ComparedScheme {
  std::string label;  // as given: a preset name or a scheme string
  Scheme scheme;
  SchemeVariants variants;
};

struct SchemeOptions {
  std::vector<std::string> schemes;            // as given, in order
  std::string rotation, drift, kick, factors;  // overrides for every scheme ("" = the scheme's own)
  bool given() const { return !schemes.empty(); }
};

// Adds --scheme (repeatable) and the four variant overrides to a study's command line.
void add_scheme_options(CLI::App& app, SchemeOptions& o);

// Adds only the four variant overrides (`cwm compare` takes its schemes as positionals).
void add_variant_overrides(CLI::App& app, SchemeOptions& o);

// The schemes with their variants: each name resolved (presets.hpp resolve_scheme), then the
// overrides applied. An unknown scheme or variant, or a scheme given twice, is an InputError.
std::vector<ComparedScheme> resolve_schemes(const SchemeOptions& o);

// What a CSV header records of the selection: each scheme's label, letters and variants.
nlohmann::json schemes_json(const std::vector<ComparedScheme>& schemes);

}  // namespace cwm::study
