// results/README.md is generated from results/README.md.in and the committed summaries: the
// placeholder grammar, its errors, and that the committed README is the expansion of the
// committed template (so every number it quotes is the committed runs' number).
#include <gtest/gtest.h>

#include "common/results_readme.hpp"
#include "core/types.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;
using testing::spit;

void write_summary(const fs::path& results) {
  fs::create_directories(results / "demo");
  spit(results / "demo" / "summary.csv",
       "# study: demo\nkey,value,description,digits\n"
       "order,1.99871,observed order,3\nerror,1.234567e-7,an error,2\ncount,864,cells,3\n"
       "name,exp_map,a text value,3\nbad,nan,not finite,3\n");
}

TEST(ResultsReadme, ExpandsPlaceholdersWithTheSummaryDigits) {
  ScratchDir dir;
  write_summary(dir.path());
  EXPECT_EQ(expand_results_readme("order {{demo.order}}, error {{demo.error}}, {{demo.count}} cells", dir.path()),
            "order 2.00, error 1.2e-7, 864 cells");
  EXPECT_EQ(expand_results_readme("{{demo.order:5}} {{demo.name}} {{demo.bad}}", dir.path()), "1.9987 exp_map NaN");
  EXPECT_EQ(expand_results_readme("no placeholders { here }", dir.path()), "no placeholders { here }");
}

TEST(ResultsReadme, RejectsStalePlaceholdersNamingThem) {
  ScratchDir dir;
  write_summary(dir.path());
  auto message = [&](const std::string& text) {
    try {
      expand_results_readme(text, dir.path());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("x {{demo.missing}}").find("has no key missing"), std::string::npos);
  EXPECT_NE(message("x {{other.order}}").find("{{other.order}}"), std::string::npos);
  EXPECT_NE(message("a\nb {{demo.order").find("line 2"), std::string::npos);
  EXPECT_NE(message("{{demoorder}}").find("is not {{study.key}}"), std::string::npos);
  EXPECT_NE(message("{{demo.order:0}}").find("digits"), std::string::npos);
}

TEST(ResultsReadme, RepeatsPerModelLinesOncePerListedModel) {
  ScratchDir dir;
  write_summary(dir.path());
  fs::create_directories(dir.path() / "model");
  spit(dir.path() / "model" / "models.json", R"({"models": [{"name": "default"}, {"name": "torch-d32"}]})");
  spit(dir.path() / "demo" / "summary.csv",
       slurp(dir.path() / "demo" / "summary.csv") + "order_torch_d32,1.0123,observed order (torch-d32),3\n");
  EXPECT_EQ(expand_results_readme("| model | order |\n{{per-model}}| {{model}} | {{demo.order@}} ({{demo.order@:5}}) |\nend {{demo.count}}\n",
                                  dir.path()),
            "| model | order |\n| default | 2.00 (1.9987) |\n| torch-d32 | 1.01 (1.0123) |\nend 864\n");
  // A model without its key fails naming the placeholder.
  spit(dir.path() / "model" / "models.json", R"({"models": [{"name": "default"}, {"name": "other"}]})");
  EXPECT_THROW(expand_results_readme("{{per-model}}{{demo.order@}}\n", dir.path()), InputError);
}

TEST(ResultsReadme, WritesOnlyWhenTheTextChanges) {
  ScratchDir dir;
  write_summary(dir.path());
  spit(dir.path() / "README.md.in", "order {{demo.order}}\n");
  const fs::path out = dir.path() / "README.md";
  EXPECT_TRUE(write_results_readme(dir.path() / "README.md.in", dir.path(), out));
  EXPECT_EQ(slurp(out), "order 2.00\n");
  EXPECT_FALSE(write_results_readme(dir.path() / "README.md.in", dir.path(), out));
}

// The committed README states the committed numbers: regenerate it with the `paper` target
// (or cwm_paper_macros) after re-running a study.
TEST(ResultsReadme, CommittedReadmeIsTheExpansionOfTheCommittedTemplate) {
  const fs::path results = fs::path(CWM_SOURCE_DIR) / "results";
  ASSERT_TRUE(fs::exists(results / "README.md.in"));
  EXPECT_EQ(slurp(results / "README.md"), expand_results_readme(slurp(results / "README.md.in"), results))
      << "results/README.md is stale: run `cmake --build build --target paper` (or build/paper/cwm_paper_macros)";
}

}  // namespace
}  // namespace cwm::study
