// The world models a world-model study runs on. results/model/models.json lists them by name, in
// order: the shipped default model, a model the PyTorch implementation trained itself, and the
// models of the learned-curl study. A study runs on every listed model unless --models names a
// subset, so that no world-model conclusion rests on one model (issue 14).
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

namespace cwm::study {

struct StudyModel {
  std::string name;               // "default", "torch-d32", ...
  std::filesystem::path weights;  // absolute
  std::string trained_by;         // "cwm", "PyTorch reference ce47b52f", ...
  std::string description;        // one line, for READMEs and figure keys
};

// Every model of results/model/models.json, in its order ("default" follows $CWM_DEFAULT_WEIGHTS
// like the CLI). InputError if the list is malformed or names a missing file.
std::vector<StudyModel> listed_models();

// The model names of a model list (a models.json) in its order, without resolving the weights
// (the results README lists the committed models). InputError if the list is malformed.
std::vector<std::string> listed_model_names(const std::filesystem::path& models_json);

// The models named in `names` ("a,b", in that order; "" or "all": every listed model).
// InputError naming an unknown or repeated name.
std::vector<StudyModel> select_models(const std::string& names);

// Adds --models NAMES to `app`, storing into `names` (default "all").
void add_models_option(CLI::App& app, std::string& names);

}  // namespace cwm::study
