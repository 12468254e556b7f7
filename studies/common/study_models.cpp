// The study model list (study_models.hpp).
#include "common/study_models.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "common/provenance.hpp"
#include "core/types.hpp"
#include "io/shipped_model.hpp"

namespace cwm::study {

namespace {

std::filesystem::path models_list() { return source_dir() / "results" / "model" / "models.json"; }

std::string required_string(const nlohmann::json& entry, const char* key, const std::string& where) {
  if (!entry.contains(key) || !entry[key].is_string())
    throw InputError(where + ": each model needs a string \"" + key + "\"");
  return entry[key].get<std::string>();
}

nlohmann::json read_list(const std::filesystem::path& list) {
  std::ifstream in(list);
  if (!in) throw InputError("cannot read the model list " + list.string());
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.contains("models") || !j["models"].is_array())
    throw InputError(list.string() + ": not a JSON object with a \"models\" array");
  return j;
}

}  // namespace

std::vector<std::string> listed_model_names(const std::filesystem::path& models_json) {
  std::vector<std::string> names;
  const nlohmann::json j = read_list(models_json);  // named: a temporary's member would dangle in the loop
  for (const nlohmann::json& e : j["models"]) names.push_back(required_string(e, "name", models_json.string()));
  return names;
}

std::vector<StudyModel> listed_models() {
  const std::filesystem::path list = models_list();
  const nlohmann::json j = read_list(list);
  std::vector<StudyModel> models;
  for (const nlohmann::json& e : j["models"]) {
    StudyModel m;
    m.name = required_string(e, "name", list.string());
    m.trained_by = required_string(e, "trained_by", list.string());
    m.description = required_string(e, "description", list.string());
    m.weights = m.name == "default" ? std::filesystem::path(io::default_weights_path())
                                    : list.parent_path() / required_string(e, "weights", list.string());
    if (!std::filesystem::exists(m.weights))
      throw InputError(list.string() + ": model \"" + m.name + "\": no file " + m.weights.string());
    models.push_back(std::move(m));
  }
  if (models.empty()) throw InputError(list.string() + ": lists no model");
  return models;
}

std::vector<StudyModel> select_models(const std::string& names) {
  std::vector<StudyModel> all = listed_models();
  if (names.empty() || names == "all") return all;
  std::vector<StudyModel> chosen;
  std::set<std::string> seen;
  for (std::size_t begin = 0; begin <= names.size();) {
    const std::size_t end = std::min(names.find(',', begin), names.size());
    const std::string name = names.substr(begin, end - begin);
    begin = end + 1;
    if (name.empty()) throw InputError("--models: an empty name in \"" + names + "\"");
    if (!seen.insert(name).second) throw InputError("--models: \"" + name + "\" named twice");
    bool found = false;
    for (const StudyModel& m : all)
      if (m.name == name) {
        chosen.push_back(m);
        found = true;
      }
    if (!found) {
      std::string known;
      for (const StudyModel& m : all) known += (known.empty() ? "" : ", ") + m.name;
      throw InputError("--models: unknown model \"" + name + "\" (listed: " + known + ")");
    }
  }
  return chosen;
}

void add_models_option(CLI::App& app, std::string& names) {
  if (names.empty()) names = "all";
  app.add_option("--models", names, "world models to run on: NAME[,NAME...] of results/model/models.json, or all")
      ->capture_default_str();
}

}  // namespace cwm::study
