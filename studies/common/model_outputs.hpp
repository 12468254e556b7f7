// How a study that runs on several world models (study_models.hpp) names one model's outputs.
// The default model keeps the names every such study had when it ran on one model only (summary
// keys, figure stems), so the paper's macros and the committed results keep their meaning; every
// other model appends its name: "defect" -> "defect_torch_d32", "ratios" -> "ratios_torch_d32".
// CSV rows carry the model's name in a `model` column instead.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "common/study_models.hpp"
#include "common/summary.hpp"

namespace cwm::study {

// "" for the model named "default", else "_" + the name in summary-key form ("torch-d32" ->
// "_torch_d32"). InputError if the name cannot become part of a key.
std::string model_suffix(const StudyModel& m);

// The figure or summary name `base` for model `m`: base + model_suffix(m).
inline std::string model_name_of(const StudyModel& m, const std::string& base) { return base + model_suffix(m); }

// A figure series' row filter that selects model `m`'s rows.
inline std::pair<std::string, std::string> model_row(const StudyModel& m) { return {"model", m.name}; }

// What the CSV header records for the models a run used: [{"name", "weights" (relative to the
// source tree)}], in run order (the resolved list, not the --models text, so a header says which
// files were read).
nlohmann::json models_config(const std::vector<StudyModel>& models);

// Adds one model's headline numbers to a study's Summary under model_name_of(m, key), the
// description naming the model unless it is the default.
class ModelSummary {
 public:
  ModelSummary(Summary& summary, const StudyModel& model) : summary_(summary), model_(model) {}
  void add(const std::string& key, const Cell& value, const std::string& description, int digits = 3);

 private:
  Summary& summary_;
  const StudyModel& model_;
};

// A paper table with the models side by side: one row per model, a first column "model", then per
// (heading, key) that model's summary value model_name_of(model, key) (NaN when it has none),
// shown with `digits` significant digits.
void write_models_table(const std::filesystem::path& path, const CsvHeader& header, const Summary& summary,
                        const std::vector<StudyModel>& models,
                        const std::vector<std::pair<std::string, std::string>>& columns, int digits = 3);

}  // namespace cwm::study
