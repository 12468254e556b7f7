// Per-model output names (model_outputs.hpp).
#include "common/model_outputs.hpp"

#include <algorithm>

#include "common/provenance.hpp"
#include "core/types.hpp"

namespace cwm::study {

std::string model_suffix(const StudyModel& m) {
  if (m.name == "default") return "";
  std::string s = "_" + m.name;
  std::transform(s.begin(), s.end(), s.begin(), [](char c) { return c == '-' ? '_' : c; });
  if (!valid_summary_key("m" + s))
    throw InputError("model name \"" + m.name + "\" cannot name outputs (use lower-case letters, digits, '-', '_')");
  return s;
}

nlohmann::json models_config(const std::vector<StudyModel>& models) {
  nlohmann::json j = nlohmann::json::array();
  for (const StudyModel& m : models)
    j.push_back({{"name", m.name}, {"weights", m.weights.lexically_proximate(source_dir()).string()}});
  return j;
}

void ModelSummary::add(const std::string& key, const Cell& value, const std::string& description, int digits) {
  summary_.add(model_name_of(model_, key), value,
               model_.name == "default" ? description : description + " (model " + model_.name + ")", digits);
}

void write_models_table(const std::filesystem::path& path, const CsvHeader& header, const Summary& summary,
                        const std::vector<StudyModel>& models,
                        const std::vector<std::pair<std::string, std::string>>& columns, int digits) {
  CsvHeader th = header;
  th.extra.emplace_back("digits", std::to_string(digits));
  std::vector<std::string> names = {"model"};
  for (const auto& c : columns) names.push_back(c.first);
  CsvWriter table(path, th, names);
  for (const StudyModel& m : models) {
    std::vector<Cell> row = {m.name};
    for (const auto& c : columns) {
      const std::string key = model_name_of(m, c.second);
      std::string value = "nan";
      for (const SummaryEntry& e : summary.entries())
        if (e.key == key) value = e.value;
      row.push_back(value);
    }
    table.row(row);
  }
  table.close();
}

}  // namespace cwm::study
