// Atomic study output: staged files are invisible until commit(); without commit the previous
// results stay intact and the staging directory disappears. In memory (an MPI rank other than 0)
// the study's CSVs are written and read back without a file or directory being created.
#include <gtest/gtest.h>
#include <unistd.h>

#include <stdexcept>

#include "common/csv.hpp"
#include "common/figure.hpp"
#include "common/output_dir.hpp"
#include "common/summary.hpp"
#include "core/types.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
namespace fs = std::filesystem;
using testing::ScratchDir;
using testing::slurp;
using testing::spit;

std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(StudyOutputDir, StagedFilesAppearOnlyOnCommit) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "results" / "convergence";
  OutputDir out(final_dir);
  EXPECT_EQ(out.staging(), final_dir / (".staging-" + std::to_string(::getpid())));
  spit(out.path("errors.csv"), "new errors\n");
  spit(out.path("order.png"), "png");
  EXPECT_TRUE(fs::exists(out.staging() / "errors.csv"));
  EXPECT_FALSE(fs::exists(final_dir / "errors.csv"));
  EXPECT_EQ(out.commit(), (std::vector<std::string>{"errors.csv", "order.png"}));
  EXPECT_EQ(listing(final_dir), (std::vector<std::string>{"errors.csv", "order.png"}));
  EXPECT_EQ(slurp(final_dir / "errors.csv"), "new errors\n");
  EXPECT_FALSE(fs::exists(out.staging()));
  EXPECT_THROW(out.commit(), InputError);
  EXPECT_THROW(out.path("late.csv"), InputError);
}

TEST(StudyOutputDir, WithoutCommitPreviousResultsStayIntact) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "cfl";
  fs::create_directories(final_dir);
  spit(final_dir / "summary.csv", "old summary\n");
  fs::path staging;
  {
    OutputDir out(final_dir);
    staging = out.staging();
    spit(out.path("summary.csv"), "half-written new summary\n");
  }  // destroyed without commit, as when a study fails
  EXPECT_EQ(slurp(final_dir / "summary.csv"), "old summary\n");
  EXPECT_FALSE(fs::exists(staging));
  EXPECT_EQ(listing(final_dir), (std::vector<std::string>{"summary.csv"}));
}

TEST(StudyOutputDir, AnExceptionDiscardsTheStagedFiles) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "hodge";
  fs::create_directories(final_dir);
  spit(final_dir / "a.csv", "old a\n");
  try {
    OutputDir out(final_dir);
    spit(out.path("a.csv"), "new a\n");
    throw std::runtime_error("the study failed midway");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(slurp(final_dir / "a.csv"), "old a\n");
  EXPECT_EQ(listing(final_dir), (std::vector<std::string>{"a.csv"}));
}

TEST(StudyOutputDir, CommitReplacesRewrittenFilesAndKeepsOthers) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "rotation";
  fs::create_directories(final_dir);
  spit(final_dir / "a.csv", "old a\n");
  spit(final_dir / "b.csv", "old b\n");
  OutputDir out(final_dir);
  spit(out.path("a.csv"), "new a\n");
  out.commit();
  EXPECT_EQ(slurp(final_dir / "a.csv"), "new a\n");
  EXPECT_EQ(slurp(final_dir / "b.csv"), "old b\n");
}

TEST(StudyOutputDir, StagingLeftByADeadProcessIsRemoved) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "sampling";
  // pid_max is at most 2^22 on Linux, so this pid cannot be alive.
  const fs::path dead = final_dir / ".staging-99999999";
  fs::create_directories(dead);
  spit(dead / "x.csv", "left by a killed run\n");
  OutputDir out(final_dir);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(out.staging()));
}

TEST(StudyOutputDir, RejectsNamesOutsideTheStagingDirectory) {
  ScratchDir scratch;
  OutputDir out(scratch.path() / "x");
  EXPECT_THROW(out.path("../escape.csv"), InputError);
  EXPECT_THROW(out.path("sub/dir.csv"), InputError);
  EXPECT_THROW(out.path(".hidden"), InputError);
  EXPECT_THROW(out.path(""), InputError);
  EXPECT_THROW(OutputDir second(scratch.path() / "x"), InputError);  // same study, same process
}

TEST(StudyOutputDir, InMemoryTheStudyReadsItsCsvBackAndNothingIsCreated) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "results" / "rotation";
  const CsvHeader header = make_header("rotation", 7);
  std::vector<std::string> names;
  {
    OutputDir out(final_dir, OutputDir::Where::Memory);
    EXPECT_TRUE(out.in_memory());
    {
      CsvWriter w(out.path("slopes.csv"), header, {"variant", "slope"});
      w.row({"boris", 2.0});
      w.row({"cayley", 0.1});
      w.close();
    }
    {
      CsvWriter unclosed(out.path("events.csv"), header, {"t"});
      unclosed.row({0.5});
    }  // stored on destruction, as a file would be flushed
    Summary s;
    s.add("order", 2.0, "the order");
    s.write(out, header);
    // The code after a sweep reads its CSV back: the same table as from a file.
    const CsvTable t = CsvTable::read(out.path("slopes.csv"));
    EXPECT_EQ(t.meta("study"), "rotation");
    EXPECT_EQ(t.where("variant", "cayley").numbers("slope"), std::vector<double>{0.1});
    EXPECT_EQ(CsvTable::read(out.path("events.csv")).rows(), 1u);
    // A figure drawn from it is not drawn (only rank 0 draws).
    Figure f;
    f.title = "slopes";
    f.series.push_back({out.path("slopes.csv"), "slope", "slope", {}, "", "s"});
    render(f, out.path("slopes"));
    names = out.commit();
    // Committed: the memory is released.
    EXPECT_THROW(CsvTable::read(out.path("missing.csv")), InputError);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"events.csv", "slopes.csv", "summary.csv"}));
  EXPECT_TRUE(listing(scratch.path()).empty()) << "an in-memory OutputDir created something";
  // A staging path released by commit or destruction can be held again.
  { OutputDir again(final_dir, OutputDir::Where::Memory); }
  OutputDir third(final_dir, OutputDir::Where::Memory);
  EXPECT_THROW(OutputDir(final_dir, OutputDir::Where::Memory), InputError);  // in use
  EXPECT_TRUE(listing(scratch.path()).empty());
}

TEST(StudyOutputDir, InMemoryWithoutCommitForgetsTheFiles) {
  ScratchDir scratch;
  const fs::path final_dir = scratch.path() / "sampling";
  fs::path csv;
  {
    OutputDir out(final_dir, OutputDir::Where::Memory);
    csv = out.path("flat.csv");
    CsvWriter w(csv, make_header("sampling", 1), {"x"});
    w.row({1});
    w.close();
    EXPECT_EQ(CsvTable::read(csv).rows(), 1u);
  }
  EXPECT_THROW(CsvTable::read(csv), InputError);
  EXPECT_TRUE(listing(scratch.path()).empty());
}

}  // namespace
}  // namespace cwm::study
