// The shipped default model is reproducible: scripts/train-default-model.sh regenerates its
// training data bit for bit (the fingerprint its weights record), so a change anywhere in the
// teacher's integration path (fields, sub-steps, noise) that would alter the model shows here.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "data/latent_dataset.hpp"
#include "io/safetensors.hpp"
#include "train/checkpoint.hpp"

namespace cwm {
namespace {

namespace fs = std::filesystem;

TEST(ShippedModel, TrainingDataIsRegeneratedBitForBit) {
  const fs::path src = CWM_SOURCE_DIR, bin = CWM_BINARY_DIR;
  const fs::path out = bin / "test-scratch" / "shipped_model_data" / "data.safetensors";
  fs::remove_all(out.parent_path());
  fs::create_directories(out.parent_path());
  const std::string cmd = "CWM_EXE='" + (bin / "lib" / "cwm").string() + "' bash '" +
                          (src / "scripts" / "train-default-model.sh").string() + "' --data-only '" + out.string() +
                          "' > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const io::File weights = io::read((src / "results" / "model" / "default.weights.safetensors").string());
  const auto training = nlohmann::json::parse(weights.metadata.at("training"));
  EXPECT_EQ(train::dataset_fingerprint(data::read_latent_dataset(out.string())),
            training.at("data_fingerprint").get<std::string>());
}

}  // namespace
}  // namespace cwm
