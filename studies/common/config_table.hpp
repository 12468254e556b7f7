// A study's parameters listed once. Each entry binds a key to a Config member; the table writes
// the CSV header's configuration (json(), key-sorted like any nlohmann object) and declares the
// command-line options of the entries that have one (--model-batch sets model_batch), so a
// parameter is named in one place instead of three (member, json(), option).
//
//   ConfigTable table() {
//     return ConfigTable()
//         .option("samples", samples, "random (T, p) pairs per dimension and field", CLI::PositiveNumber)
//         .value("t_min", t_min)            // in the header, not on the command line
//         .weights("weights", weights)      // --weights (default: the shipped model), relative in the header
//         .models("models", models);        // --models (default: all of results/model/models.json)
//   }
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace cwm::study {

class ConfigTable {
 public:
  // In the header only.
  template <class V>
  ConfigTable& value(const std::string& key, const V& member) {
    entries_.push_back({key, [&member] { return nlohmann::json(member); }, {}});
    return *this;
  }
  // In the header, and set by --<key with '-' for '_'>.
  template <class V>
  ConfigTable& option(const std::string& key, V& member, const std::string& doc,
                      std::optional<CLI::Validator> check = std::nullopt) {
    entries_.push_back({key, [&member] { return nlohmann::json(member); }, [key, &member, doc, check](CLI::App& app) {
                          CLI::Option* o = app.add_option(flag_of(key), member, doc)->capture_default_str();
                          if (check) o->check(*check);
                        }});
    return *this;
  }
  // A fixed value the results depend on (a solver's name, a bound that is off).
  ConfigTable& constant(const std::string& key, nlohmann::json v);
  // The world-model weights: --weights (default: the shipped model); the header holds the path
  // relative to the source tree.
  ConfigTable& weights(const std::string& key, std::string& member);
  // The world models to run on (study_models.hpp): --models (default: every listed model); the
  // header holds the names as given.
  ConfigTable& models(const std::string& key, std::string& member);

  nlohmann::json json() const;
  void add_options(CLI::App& app) const;

  static std::string flag_of(const std::string& key);  // "model_batch" -> "--model-batch"

 private:
  struct Entry {
    std::string key;
    std::function<nlohmann::json()> to_json;
    std::function<void(CLI::App&)> add_option;  // empty: not on the command line
  };
  std::vector<Entry> entries_;
};

}  // namespace cwm::study
