// Latency statistics the benchmarks share: the q-quantile of a sample by
// index into the sorted values (no interpolation), as every benchmark here
// reports p50 / p99 (0 when empty), its JSON form (base/json_number.h), and
// elapsed milliseconds.
#ifndef LOOPMAP_BENCH_PERCENTILE_H_
#define LOOPMAP_BENCH_PERCENTILE_H_

#include <algorithm>
#include <chrono>
#include <vector>

#include "base/json_number.h"

namespace loopmap {

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// {"p50": .., "p99": .., "max": ..} of `v` (0 when empty, null if not finite).
inline nlohmann::ordered_json PercentilesJson(const std::vector<double>& v) {
  return {{"p50", JsonNumber(Percentile(v, 0.5))},
          {"p99", JsonNumber(Percentile(v, 0.99))},
          {"max", JsonNumber(v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()))}};
}

// Wall milliseconds since `start`.
inline double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace loopmap

#endif  // LOOPMAP_BENCH_PERCENTILE_H_
