#include "core/allocator.hpp"

#include <malloc.h>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <cstdint>
#include <cstdlib>

namespace cwm {

void tune_allocator_for_batches() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

void back_heap_with_huge_pages(std::size_t bytes) {
#if defined(__GLIBC__) && defined(__linux__)
  // Grow the heap's top chunk by `bytes` now (a block that size, freed at once: the trim threshold
  // above keeps it), then advise the 2 MiB-aligned part of it. malloc carves later blocks from it.
  void* block = std::malloc(bytes);
  if (!block) return;
  const auto begin = reinterpret_cast<std::uintptr_t>(block);
  std::free(block);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  if (first < end && end - first >= kHuge)
    madvise(reinterpret_cast<void*>(first), (end - first) & ~(kHuge - 1), MADV_HUGEPAGE);
#else
  (void)bytes;
#endif
}

}  // namespace cwm
