// Latency statistics the benchmarks share: the q-quantile of a sample by
// index into the sorted values (no interpolation), as every benchmark here
// reports p50 / p99 (0 when empty), its JSON form, and elapsed milliseconds.
#ifndef LOOPMAP_BENCH_PERCENTILE_H_
#define LOOPMAP_BENCH_PERCENTILE_H_

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace loopmap {

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// {"p50": .., "p99": .., "max": ..} of `v`, milliseconds to 3 decimals.
inline std::string PercentilesJson(const std::vector<double>& v) {
  char out[128];
  std::snprintf(out, sizeof(out), R"({"p50": %.3f, "p99": %.3f, "max": %.3f})", Percentile(v, 0.5),
                Percentile(v, 0.99), v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
  return out;
}

// Wall milliseconds since `start`.
inline double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace loopmap

#endif  // LOOPMAP_BENCH_PERCENTILE_H_
