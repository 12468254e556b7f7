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

const fs::path kSource = CWM_SOURCE_DIR, kBinary = CWM_BINARY_DIR;

// Regenerates the training data into `name` under the scratch directory; returns its fingerprint.
std::string regenerate(const std::string& name) {
  const fs::path out = kBinary / "test-scratch" / "shipped_model_data" / name;
  fs::remove_all(out);
  fs::create_directories(out.parent_path());
  const std::string cmd = "CWM_EXE='" + (kBinary / "lib" / "cwm").string() + "' bash '" +
                          (kSource / "scripts" / "train-default-model.sh").string() + "' --data-only '" + out.string() +
                          "' > /dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return train::dataset_fingerprint(data::read_latent_dataset(out.string()));
}

TEST(ShippedModel, TrainingDataIsRegeneratedBitForBit) {
#ifdef CWM_SANITIZED
  // A sanitizer build integrates the teacher with other rounding (no FMA contraction, see
  // CMakeLists.txt), so the shipped fingerprint, a property of the Release x86-64-v3 build, cannot
  // match; it still shows that the regeneration is deterministic.
  EXPECT_EQ(regenerate("a.safetensors"), regenerate("b.safetensors"));
#else
  const io::File weights = io::read((kSource / "results" / "model" / "default.weights.safetensors").string());
  const auto training = nlohmann::json::parse(weights.metadata.at("training"));
  EXPECT_EQ(regenerate("data.safetensors"), training.at("data_fingerprint").get<std::string>());
#endif
}

}  // namespace
}  // namespace cwm
