// The libFuzzer main of every fuzz target: one object file, linked into fuzz_<entry> for each
// entry of fuzz_entries.hpp (tests/fuzz/CMakeLists.txt), so that the heavy headers are compiled
// once rather than once per target. The executable's own name picks the entry it fuzzes. An entry
// returns normally on success and on a clean cwm::InputError; anything else escapes, and
// libFuzzer reports it as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "fuzz/fuzz_entries.hpp"

namespace {
const std::function<void(const uint8_t*, size_t)>* entry = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  (void)argc;
  const std::string exe = std::filesystem::path((*argv)[0]).filename().string();
  const std::string prefix = "fuzz_";
  const auto it = exe.starts_with(prefix) ? cwm::fuzz::entries().find(exe.substr(prefix.size()))
                                          : cwm::fuzz::entries().end();
  if (it == cwm::fuzz::entries().end()) {
    std::fprintf(stderr, "%s: the executable's name must be fuzz_<entry> of tests/fuzz/fuzz_entries.hpp\n",
                 exe.c_str());
    std::exit(2);
  }
  entry = &it->second;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (*entry)(data, size);
  return 0;
}
