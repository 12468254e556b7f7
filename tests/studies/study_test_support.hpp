// A scratch directory per test, removed afterwards (tests of the study plumbing write files),
// and running a study executable from a smoke test.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cwm::study::testing {

class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("cwm-study-test-" + std::to_string(::getpid()) + "-" + info->test_suite_name() + "-" + info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// A study executable of the build tree.
inline std::filesystem::path study_executable(const std::string& name) {
  return std::filesystem::path(CWM_BINARY_DIR) / "studies" / name;
}

// Runs `<study> <args>` with stdout into <log>.out and stderr into <log>.err; returns its exit
// status (-1 if it did not exit normally).
inline int run_study(const std::string& study, const std::string& args, const std::filesystem::path& log) {
  std::ostringstream cmd;  // an ostringstream: GCC 12 warns falsely (-Wrestrict) on "'" + std::string
  cmd << '\'' << study_executable(study).string() << "' " << args << " >'" << log.string() << ".out' 2>'"
      << log.string() << ".err' </dev/null";
  const int status = std::system(cmd.str().c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// One bad option of a study: its arguments and a word the one-line message must mention.
struct BadOption {
  std::string args, mentions;
};

// Runs `<study> --quick <args>` for each bad option: a nonzero exit, exactly one line on stderr
// that mentions the option, and nothing in the output folder.
inline void expect_bad_options_refused(const std::string& study, const std::vector<BadOption>& cases) {
  ScratchDir scratch;
  for (const BadOption& c : cases) {
    const std::filesystem::path out = scratch.path() / "out", log = scratch.path() / "bad";
    EXPECT_NE(run_study(study, "--quick " + c.args + " --out-dir '" + out.string() + "'", log), 0) << c.args;
    const std::string err = slurp(log.string() + ".err");
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.args << ": " << err;
    EXPECT_NE(err.find(c.mentions), std::string::npos) << c.args << ": " << err;
    EXPECT_TRUE(!std::filesystem::exists(out) || std::filesystem::is_empty(out)) << c.args << ": output written";
  }
}

}  // namespace cwm::study::testing
