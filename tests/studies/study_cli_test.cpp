// The command line every study shares, the progress bar's formatting and the thread-count
// independence of parallel_for.
#include <gtest/gtest.h>

#include <atomic>

#include "common/parallel.hpp"
#include "common/progress.hpp"
#include "common/provenance.hpp"
#include "common/study_cli.hpp"

namespace cwm::study {
namespace {

TEST(StudyCli, DefaultsAndCommonOptions) {
  ParseResult r = try_parse_cli({}, "convergence", "test");
  ASSERT_TRUE(r.options);
  EXPECT_EQ(r.options->study, "convergence");
  EXPECT_FALSE(r.options->quick);
  EXPECT_EQ(r.options->seed, 7u);
  EXPECT_GE(r.options->threads, 1);
  EXPECT_EQ(r.options->out_dir, source_dir() / "results" / "convergence");

  r = try_parse_cli({"--quick", "--seed", "11", "--threads", "3", "--out-dir", "/tmp/x"}, "cfl", "test");
  ASSERT_TRUE(r.options);
  EXPECT_TRUE(r.options->quick);
  EXPECT_EQ(r.options->seed, 11u);
  EXPECT_EQ(r.options->threads, 3);
  EXPECT_EQ(r.options->out_dir, "/tmp/x");
}

TEST(StudyCli, StudyOptionsComeThroughTheHook) {
  double t_end = 1.0;
  std::vector<std::string> schemes;
  const auto hook = [&](CLI::App& app) {
    app.add_option("--t-end", t_end, "horizon");
    app.add_option("--scheme", schemes, "schemes to compare");
  };
  const ParseResult r = try_parse_cli({"--t-end", "2.5", "--scheme", "baoab", "--scheme", "euler"}, "s", "t", hook);
  ASSERT_TRUE(r.options);
  EXPECT_EQ(t_end, 2.5);
  EXPECT_EQ(schemes, (std::vector<std::string>{"baoab", "euler"}));
}

TEST(StudyCli, UnknownFlagsPrintOneLineAndExitTwo) {
  ::testing::internal::CaptureStderr();
  const ParseResult r = try_parse_cli({"--no-such-flag"}, "rotation", "test");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(r.options);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(err.rfind("rotation: ", 0), 0u) << err;
  EXPECT_NE(err.find("--no-such-flag"), std::string::npos) << err;

  EXPECT_EXIT(parse_cli(2, std::array<char*, 3>{const_cast<char*>("x"), const_cast<char*>("--bogus"), nullptr}.data(),
                        "rotation", "test"),
              ::testing::ExitedWithCode(2), "rotation: .*--bogus");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(try_parse_cli({"--threads", "0"}, "rotation", "test").exit_code, 2);
  ::testing::internal::GetCapturedStderr();
}

TEST(StudyCli, HelpExitsZero) {
  ::testing::internal::CaptureStdout();
  const ParseResult r = try_parse_cli({"--help"}, "sampling", "Samples the invariant law.");
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_FALSE(r.options);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(out.find("Samples the invariant law."), std::string::npos);
  EXPECT_NE(out.find("--quick"), std::string::npos);
}

TEST(StudyCli, HeaderMarksQuickRunsButNotThreads) {
  StudyOptions o;
  o.study = "hodge";
  o.seed = 3;
  o.quick = true;
  o.threads = 8;
  const CsvHeader h = make_header(o, {{"n", 10}});
  EXPECT_EQ(h.study, "hodge");
  EXPECT_EQ(h.seed, 3u);
  EXPECT_EQ(h.config.dump(), "{\"n\":10}");
  EXPECT_EQ(h.extra, (std::vector<std::pair<std::string, std::string>>{{"quick", "true"}}));
}

TEST(StudyCli, GuardedTurnsExceptionsIntoExitOne) {
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(guarded("cfl", [] { throw std::runtime_error("dt too large"); }), 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "cfl: error: dt too large\n");
  EXPECT_EQ(guarded("cfl", [] {}), 0);
}

TEST(StudyParallel, ResultsDoNotDependOnTheThreadCount) {
  auto run = [](int threads) {
    std::vector<std::uint64_t> out(1000);
    parallel_for(out.size(), threads, [&](size_t i) { out[i] = derive_seed(7, i) % 1000003; });
    return out;
  };
  const auto one = run(1);
  EXPECT_EQ(run(2), one);
  EXPECT_EQ(run(7), one);
  EXPECT_NE(derive_seed(7, 0), derive_seed(7, 1));
  EXPECT_NE(derive_seed(7, 0), derive_seed(8, 0));
  EXPECT_THROW(parallel_for(100, 4, [](size_t i) { if (i == 50) throw std::runtime_error("item 50"); }),
               std::runtime_error);
}

TEST(StudyProgress, SilentWhenDisabledAndFormatsDurations) {
  ::testing::internal::CaptureStderr();
  {
    Progress p("silent", 10, false);
    for (int i = 0; i < 10; ++i) p.advance();
    EXPECT_EQ(p.done(), 10u);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  ::testing::internal::CaptureStderr();
  {
    Progress p("drawn", 4, true);
    p.advance(4);
  }
  const std::string drawn = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(drawn.find("drawn ["), std::string::npos) << drawn;
  EXPECT_NE(drawn.find("100% 4/4"), std::string::npos) << drawn;
  EXPECT_EQ(Progress::format_duration(12.4), "12s");
  EXPECT_EQ(Progress::format_duration(185), "3m05s");
  EXPECT_EQ(Progress::format_duration(3720), "1h02m");
}

}  // namespace
}  // namespace cwm::study
