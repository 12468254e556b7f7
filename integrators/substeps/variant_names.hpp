// The names by which the CLI, the studies and the scheme presets choose sub-step variants, and
// one-line descriptions for `cwm schemes`. Parsing an unknown name throws cwm::InputError listing
// the known ones.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "integrators/substeps/drift.hpp"
#include "integrators/substeps/kick.hpp"
#include "integrators/substeps/metric.hpp"
#include "integrators/substeps/rotation.hpp"

namespace cwm {

RotationVariant parse_rotation_variant(const std::string& name);
DriftVariant parse_drift_variant(const std::string& name);
KickVariant parse_kick_variant(const std::string& name);
Metric parse_metric_name(const std::string& name);
MetricFactors parse_metric_factors(const std::string& name);

std::string to_string(RotationVariant v);
std::string to_string(DriftVariant v);
std::string to_string(KickVariant v);
std::string to_string(Metric m);
std::string to_string(MetricFactors f);

// (name, description) of every value, in documentation order.
const std::vector<std::pair<std::string, std::string>>& rotation_variant_docs();
const std::vector<std::pair<std::string, std::string>>& drift_variant_docs();
const std::vector<std::pair<std::string, std::string>>& kick_variant_docs();
const std::vector<std::pair<std::string, std::string>>& metric_docs();
const std::vector<std::pair<std::string, std::string>>& metric_factor_docs();

}  // namespace cwm
