// The CPU time of the calling thread (CLOCK_THREAD_CPUTIME_ID), for cost measurements that a
// parallel sweep's other threads do not inflate. A measurement, not a result: never in a study CSV.
#pragma once
#include <ctime>

namespace cwm::study {

inline double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace cwm::study
