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

#if defined(__GLIBC__) && defined(__linux__)
namespace {
// The heap's stretch below its first huge page (back_heap_with_huge_pages), never freed: freeing
// it would return it to the top chunk. Volatile, because the compiler may drop a malloc whose
// result nothing reads.
void* volatile set_aside_below_huge_pages = nullptr;
}  // namespace
#endif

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
  if (first >= end || end - first < kHuge) return;
  madvise(reinterpret_cast<void*>(first), (end - first) & ~(kHuge - 1), MADV_HUGEPAGE);
  // The top chunk starts at `begin`, below the first huge page by up to 2 MiB (where the break
  // lies is random), and malloc carves from its low end: without more, the process's first
  // blocks (the weights, at B = 1 most of what it allocates) would fill those 4 KiB pages, one
  // fault each, before reaching the huge ones. So that stretch is allocated now and kept for the
  // process's life: address space only, its pages are never touched. (A chunk of a request of
  // n bytes, n a multiple of 16, spans n + 16 bytes from 16 below the pointer: this one ends at
  // `first`, where the top chunk then starts.)
  if (first - begin >= 4096) set_aside_below_huge_pages = std::malloc(first - begin);
#else
  (void)bytes;
#endif
}

}  // namespace cwm
