// ConfigTable (config_table.hpp).
#include "common/config_table.hpp"

#include <filesystem>

#include "common/provenance.hpp"
#include "common/study_cli.hpp"
#include "common/study_models.hpp"

namespace cwm::study {

ConfigTable& ConfigTable::constant(const std::string& key, nlohmann::json v) {
  entries_.push_back({key, [v] { return v; }, {}});
  return *this;
}

ConfigTable& ConfigTable::weights(const std::string& key, std::string& member) {
  entries_.push_back({key,
                      [&member] { return nlohmann::json(std::filesystem::path(member).lexically_relative(source_dir()).string()); },
                      [&member](CLI::App& app) { add_weights_option(app, member); }});
  return *this;
}

ConfigTable& ConfigTable::models(const std::string& key, std::string& member) {
  entries_.push_back({key, [&member] { return nlohmann::json(member); },
                      [&member](CLI::App& app) { add_models_option(app, member); }});
  return *this;
}

nlohmann::json ConfigTable::json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const Entry& e : entries_) j[e.key] = e.to_json();
  return j;
}

void ConfigTable::add_options(CLI::App& app) const {
  for (const Entry& e : entries_)
    if (e.add_option) e.add_option(app);
}

std::string ConfigTable::flag_of(const std::string& key) {
  std::string f = "--" + key;
  for (char& c : f)
    if (c == '_') c = '-';
  return f;
}

}  // namespace cwm::study
