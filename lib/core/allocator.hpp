// Allocator tuning for batched numerics.
//
// A batch temporary (for example the query features phi(z) of 256 points: 256 x 272 doubles,
// 557 KB) is above glibc's default mmap threshold, so every sub-step would map fresh pages,
// fault them in, clear them and unmap them again: on this project's machines that kernel work
// was more than half of a B = 256 rollout's time. Raising the mmap and trim thresholds keeps such
// blocks in the heap and reuses them. The executables (cwm, the studies, the benchmarks) call
// this once at start-up; a program embedding the library may call it too. It changes no result.
#pragma once

namespace cwm {

void tune_allocator_for_batches();

}  // namespace cwm
