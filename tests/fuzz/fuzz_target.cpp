// The libFuzzer executable of one entry of fuzz_entries.hpp, chosen at compile time
// (CWM_FUZZ_ENTRY, tests/fuzz/CMakeLists.txt). An entry returns normally on success and on a
// clean cwm::InputError; anything else escapes, and libFuzzer reports it as a crash.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  cwm::fuzz::CWM_FUZZ_ENTRY(data, size);
  return 0;
}
