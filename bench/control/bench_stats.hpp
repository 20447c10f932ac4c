#pragma once
// What the control benchmarks measure with: thread CPU time and nearest-rank percentiles.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace scv::bench {

// CPU time of this thread, ms: on a machine shared with other jobs the wall time of a solve includes
// time slices given to other processes; the thread CPU time does not.
inline double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

inline double percentile(std::vector<double> v, double p) {  // nearest rank
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t k = static_cast<size_t>(std::ceil(p / 100.0 * v.size()));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

}  // namespace scv::bench
