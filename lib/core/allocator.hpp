// Allocator tuning for batched numerics.
//
// A batch temporary (for example the query features phi(z) of 256 points: 256 x 272 doubles,
// 557 KB) is above glibc's default mmap threshold, so every sub-step would map fresh pages,
// fault them in, clear them and unmap them again: on this project's machines that kernel work
// was more than half of a B = 256 rollout's time. Raising the mmap and trim thresholds keeps such
// blocks in the heap and reuses them. The executables (cwm, the studies, the benchmarks) call
// this once at start-up; a program embedding the library may call it too. It changes no result.
#pragma once
#include <cstddef>

namespace cwm {

void tune_allocator_for_batches();

// Backs the next `bytes` of the heap with transparent huge pages (madvise; the machines' THP mode
// is "madvise"). A short process such as `cwm rollout` at B = 1 spends most of its time in page
// faults, about 9 us each on this project's VMs, one per fresh 4 KiB page of the weights it reads,
// parses and copies (some 700 in all); one 2 MiB fault replaces 512 of them. Called by the cwm
// executables at start-up, after tune_allocator_for_batches. Best effort: without THP nothing
// changes. It changes no result.
void back_heap_with_huge_pages(std::size_t bytes);

}  // namespace cwm
