// A model's Phase-2 training data, regenerated from what its weights record. `cwm train` copies
// the data set's teacher into the weights' __metadata__ (data_teacher_spec, data_teacher_options)
// beside the configuration (config) and the data's fingerprint (training.data_fingerprint);
// `cwm make-data` made the data from exactly these with data::generate_teacher_data. Calling that
// function again with them gives the data back bit for bit (on the ISA level the shipped model was
// trained on, tests/train/shipped_model_data_test.cpp), so a study neither stores the data nor
// retypes scripts/train-default-model.sh's options, and it can say whether it got the same data.
#pragma once
#include <filesystem>
#include <memory>
#include <string>

#include "data/latent_dataset.hpp"
#include "integrators/fields/field.hpp"
#include "integrators/schemes/stepper.hpp"
#include "model/config.hpp"

namespace cwm::study {

struct RegeneratedData {
  data::LatentDataset data;
  ModelConfig config;                      // the configuration the teacher integrated with
  std::unique_ptr<Field<double>> teacher;  // the teacher's force field (potential and curl, no control)
  StepParams step;                         // the teacher's step constants (data::step_params_of)
  std::string fingerprint;                 // train::dataset_fingerprint of `data`
  std::string recorded_fingerprint;        // the weights' training.data_fingerprint
  bool fingerprint_matches() const { return fingerprint == recorded_fingerprint; }
};

// InputError naming the weights file when its metadata lacks the teacher, its options or the
// fingerprint (a model not trained by `cwm train` on `cwm make-data` data).
RegeneratedData regenerate_training_data(const std::filesystem::path& weights);

}  // namespace cwm::study
