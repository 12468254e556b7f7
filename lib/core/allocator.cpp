#include "core/allocator.hpp"

#include <malloc.h>

namespace cwm {

void tune_allocator_for_batches() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace cwm
