// Every input the fuzzers ever found failing (tests/fuzz/regressions/<target>/<file>), fed to the
// same entry function as the fuzz target, in the ordinary build: it must end in success or a clean
// cwm::InputError, never in a crash, another exception or a broken round trip. scripts/fuzz.sh
// copies each new crash or timeout here; the bug is fixed in the parser, the file stays.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz/fuzz_entries.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kRegressions = fs::path(CWM_SOURCE_DIR) / "tests" / "fuzz" / "regressions";

std::vector<uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FuzzRegressions, EveryDirectoryNamesATarget) {
  if (!fs::is_directory(kRegressions)) GTEST_SKIP() << "no fuzzer has found a failing input yet";
  for (const auto& d : fs::directory_iterator(kRegressions))
    EXPECT_TRUE(d.is_directory() && cwm::fuzz::entries().count(d.path().filename().string()))
        << d.path() << " is not the directory of a fuzz target";
}

TEST(FuzzRegressions, EveryFailingInputIsRejectedCleanly) {
  int fed = 0;
  for (const auto& [target, entry] : cwm::fuzz::entries()) {
    const fs::path dir = kRegressions / target;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(dir))
      if (f.is_regular_file()) files.push_back(f.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      const std::vector<uint8_t> bytes = read_bytes(f);
      EXPECT_NO_THROW(entry(bytes.data(), bytes.size())) << target << ": " << f.filename();
      ++fed;
    }
  }
  if (fed == 0) GTEST_SKIP() << "no fuzzer has found a failing input yet";
}

}  // namespace
