// The study CSV format: exact round trip of doubles, the provenance header, the reader.
#include <gtest/gtest.h>


#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <regex>

#include "common/csv.hpp"
#include "common/provenance.hpp"
#include "core/types.hpp"
#include "studies/study_test_support.hpp"

namespace cwm::study {
namespace {
using testing::ScratchDir;
using testing::slurp;
using testing::spit;

CsvHeader test_header() {
  CsvHeader h = make_header("convergence", 7, {{"dt", 0.01}, {"scheme", "baoab"}});
  h.extra = {{"note", "round trip"}};
  return h;
}

TEST(StudyCsv, DoublesRoundTripBitForBit) {
  ScratchDir dir;
  std::mt19937_64 rng(3);
  std::vector<double> values = {0.1,
                                1.0 / 3.0,
                                -2.5e-310,  // subnormal
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::epsilon(),
                                -0.0,
                                1e22,
                                123456789012345678.0};
  for (int i = 0; i < 1000; ++i) values.push_back(std::bit_cast<double>((rng() & ~(0x7FFull << 52)) | ((rng() % 2046 + 1) << 52)));
  {
    CsvWriter w(dir.path() / "x.csv", test_header(), {"i", "value", "label"});
    for (size_t i = 0; i < values.size(); ++i) w.row({i, values[i], "v" + std::to_string(i)});
    w.close();
  }
  const CsvTable t = CsvTable::read(dir.path() / "x.csv");
  ASSERT_EQ(t.rows(), values.size());
  const std::vector<double> back = t.numbers("value");
  for (size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back[i]), std::bit_cast<std::uint64_t>(values[i])) << "row " << i;
  EXPECT_EQ(t.numbers("i")[41], 41.0);
  EXPECT_EQ(t.cell(41, "label"), "v41");
}

TEST(StudyCsv, NonFiniteValuesAreSpelledPortably) {
  EXPECT_EQ(format_double(std::nan("")), "nan");
  EXPECT_EQ(format_double(-std::nan("")), "nan");
  EXPECT_EQ(format_double(INFINITY), "inf");
  EXPECT_EQ(format_double(-INFINITY), "-inf");
  double v = 0;
  ASSERT_TRUE(parse_double("-inf", v));
  EXPECT_EQ(v, -INFINITY);
  ASSERT_TRUE(parse_double("nan", v));
  EXPECT_TRUE(std::isnan(v));
  EXPECT_FALSE(parse_double("1.5x", v));
  EXPECT_FALSE(parse_double("", v));
  EXPECT_FALSE(parse_double("baoab", v));
}

TEST(StudyCsv, HeaderCarriesProvenanceAndNoTimestamp) {
  ScratchDir dir;
  {
    CsvWriter w(dir.path() / "h.csv", test_header(), {"h", "error"});
    w.row({0.1, 1e-3});
    w.close();
  }
  const std::string text = slurp(dir.path() / "h.csv");
  const std::string rev = git_revision();
  EXPECT_NE(text.find("# study: convergence\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# git: " + rev + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# cwm: " + toolkit_version() + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# seed: 7\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# config: {\"dt\":0.01,\"scheme\":\"baoab\"}\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# note: round trip\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nh,error\n0.10000000000000001,0.001\n"), std::string::npos) << text;
  // Nothing that changes from run to run: no dates, clock times or host names.
  EXPECT_FALSE(std::regex_search(text, std::regex(R"(\d{4}-\d{2}-\d{2}|\d{2}:\d{2}:\d{2})"))) << text;
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  if (std::string(host).size() >= 3) {
    EXPECT_EQ(text.find(host), std::string::npos);
  }
  // The revision is a 40-hex commit (optionally -dirty) inside a repository.
  EXPECT_TRUE(std::regex_match(rev, std::regex("[0-9a-f]{40}(-dirty)?"))) << rev;

  const CsvTable t = CsvTable::read(dir.path() / "h.csv");
  EXPECT_EQ(t.meta("study"), "convergence");
  EXPECT_EQ(t.meta("git"), rev);
  EXPECT_EQ(t.meta("seed"), "7");
  EXPECT_EQ(t.columns(), (std::vector<std::string>{"h", "error"}));
}

TEST(StudyCsv, WritingTwiceGivesTheSameBytes) {
  ScratchDir dir;
  for (const char* name : {"a.csv", "b.csv"}) {
    CsvWriter w(dir.path() / name, test_header(), {"k", "x"});
    for (int k = 0; k < 50; ++k) w.row({k, std::sin(k * 0.37)});
    w.close();
  }
  EXPECT_EQ(slurp(dir.path() / "a.csv"), slurp(dir.path() / "b.csv"));
}

TEST(StudyCsv, GitRevisionOfANonRepositoryIsUnknown) {
  ScratchDir dir;
  EXPECT_EQ(git_revision(dir.path()), "unknown");
}

// The revision is the newest commit that changed code: committing re-run results on top of it
// leaves it unchanged (so the rerun reproduces the committed headers), and only edits outside
// results/ and paper/ make the tree dirty.
TEST(StudyCsv, GitRevisionIsTheNewestCodeCommit) {
  ScratchDir dir;
  const std::string git = "git -C '" + dir.path().string() + "' -c user.name=t -c user.email=t@t ";
  auto sh = [](const std::string& c) { return std::system((c + " >/dev/null 2>&1").c_str()); };
  auto head = [&] {
    const std::string out = (dir.path() / "head.txt").string();
    EXPECT_EQ(std::system((git + "rev-parse HEAD >'" + out + "' 2>/dev/null").c_str()), 0);
    std::string h = slurp(out);
    std::filesystem::remove(out);
    while (!h.empty() && h.back() == '\n') h.pop_back();
    return h;
  };
  ASSERT_EQ(sh(git + "init -q"), 0);
  spit(dir.path() / "code.cpp", "int main() {}\n");
  ASSERT_EQ(sh(git + "add code.cpp && " + git + "commit -q -m code"), 0);
  const std::string code_commit = head();
  ASSERT_EQ(code_commit.size(), 40u);
  EXPECT_EQ(git_revision(dir.path()), code_commit);
  std::filesystem::create_directories(dir.path() / "results" / "s");
  spit(dir.path() / "results" / "s" / "summary.csv", "key,value\n");
  ASSERT_EQ(sh(git + "add results && " + git + "commit -q -m results"), 0);
  EXPECT_NE(head(), code_commit);
  EXPECT_EQ(git_revision(dir.path()), code_commit);  // results-only commits do not count
  spit(dir.path() / "results" / "s" / "summary.csv", "key,value\nx,1\n");
  EXPECT_EQ(git_revision(dir.path()), code_commit);  // nor do uncommitted results
  spit(dir.path() / "code.cpp", "int main() { return 0; }\n");
  EXPECT_EQ(git_revision(dir.path()), code_commit + "-dirty");
}

TEST(StudyCsv, TextWithCommasAndQuotesRoundTrips) {
  ScratchDir dir;
  {
    CsvWriter w(dir.path() / "q.csv", test_header(), {"description", "x"});
    w.row({"fitted order, BAOAB", 1.0});
    w.row({"a \"quoted\" word", 2.0});
    w.row({"#not a comment", 3.0});
    w.close();
  }
  const CsvTable t = CsvTable::read(dir.path() / "q.csv");
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.cell(0, "description"), "fitted order, BAOAB");
  EXPECT_EQ(t.cell(1, "description"), "a \"quoted\" word");
  EXPECT_EQ(t.cell(2, "description"), "#not a comment");
  EXPECT_EQ(CsvTable::parse(t.to_text(), "again").cell(0, "description"), "fitted order, BAOAB");
}

TEST(StudyCsv, MisuseThrowsInputError) {
  ScratchDir dir;
  CsvWriter w(dir.path() / "m.csv", test_header(), {"a", "b"});
  EXPECT_THROW(w.row({1.0}), InputError);
  EXPECT_THROW(w.row({1.0, "two\nlines"}), InputError);
  EXPECT_THROW(CsvWriter(dir.path() / "n.csv", test_header(), {"a,b"}), InputError);
  CsvHeader bad = test_header();
  bad.extra = {{"key", "line\nbreak"}};
  EXPECT_THROW(CsvWriter(dir.path() / "o.csv", bad, {"a"}), InputError);
  EXPECT_THROW(CsvTable::parse("# only a comment\n", "t"), InputError);
  EXPECT_THROW(CsvTable::parse("a,b\n1,2,3\n", "t"), InputError);
  EXPECT_THROW(CsvTable::parse("a,a\n", "t"), InputError);
  const CsvTable t = CsvTable::parse("a,b\n1,x\n", "t");
  EXPECT_THROW(t.numbers("b"), InputError);
  EXPECT_THROW(t.numbers("c"), InputError);
  EXPECT_THROW(t.meta("git"), InputError);
}

TEST(StudyCsv, WhereSelectsRowsByTextOrNumber) {
  const CsvTable t = CsvTable::parse("# study: s\nscheme,h,e\nbaoab,0.1,1\nboris,0.1,2\nbaoab,0.05,3\n", "t");
  const CsvTable b = t.where("scheme", "baoab");
  EXPECT_EQ(b.numbers("e"), (std::vector<double>{1, 3}));
  EXPECT_EQ(t.where("h", "1e-1").numbers("e"), (std::vector<double>{1, 2}));
  EXPECT_EQ(b.meta("study"), "s");
  EXPECT_EQ(t.where("scheme", "none").rows(), 0u);
}

}  // namespace
}  // namespace cwm::study
