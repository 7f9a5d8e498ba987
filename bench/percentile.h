// The q-quantile of a sample by index into the sorted values (no
// interpolation), as every benchmark here reports p50 / p99; 0 when empty.
#ifndef LOOPMAP_BENCH_PERCENTILE_H_
#define LOOPMAP_BENCH_PERCENTILE_H_

#include <algorithm>
#include <vector>

namespace loopmap {

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace loopmap

#endif  // LOOPMAP_BENCH_PERCENTILE_H_
