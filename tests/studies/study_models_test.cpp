// The study model list: results/model/models.json parses, every listed file exists and loads as a
// world model, --models selects by name in the given order, and bad names are refused.
#include <gtest/gtest.h>

#include "common/study_cli.hpp"
#include "common/study_models.hpp"
#include "core/types.hpp"
#include "model/model_io.hpp"

namespace cwm::study {
namespace {

TEST(StudyModels, ListHoldsTheDefaultAndAModelCwmDidNotTrain) {
  const std::vector<StudyModel> all = listed_models();
  ASSERT_GE(all.size(), 2u);
  EXPECT_EQ(all.front().name, "default");
  EXPECT_EQ(all.front().weights, shipped_weights());
  bool foreign = false;
  for (const StudyModel& m : all) {
    EXPECT_FALSE(m.description.empty()) << m.name;
    const WorldModel<double> model = load_world_model(m.weights.string());
    EXPECT_EQ(model.config().latent_dim, 16) << m.name;
    if (m.trained_by != "cwm") foreign = true;
  }
  EXPECT_TRUE(foreign) << "no listed model was trained outside cwm";
}

TEST(StudyModels, SelectionKeepsTheGivenOrder) {
  EXPECT_EQ(select_models("").size(), listed_models().size());
  EXPECT_EQ(select_models("all").size(), listed_models().size());
  const std::vector<StudyModel> two = select_models("torch-d32,default");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].name, "torch-d32");
  EXPECT_EQ(two[1].name, "default");
}

TEST(StudyModels, UnknownOrRepeatedNamesAreRefused) {
  EXPECT_THROW(select_models("nonexistent"), InputError);
  EXPECT_THROW(select_models("default,default"), InputError);
  EXPECT_THROW(select_models("default,"), InputError);
}

TEST(StudyModels, ModelsOptionParses) {
  std::string names;
  const ParseResult r = try_parse_cli({"--models", "torch-d32"}, "s", "t", [&](CLI::App& app) { add_models_option(app, names); });
  ASSERT_TRUE(r.options);
  EXPECT_EQ(names, "torch-d32");
}

}  // namespace
}  // namespace cwm::study
