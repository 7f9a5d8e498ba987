// Private to core/appearance: the two halves of the Haar score, written once
// so that HaarScore, HaarIndex::Query and HaarIndex::BruteForceQuery compute
// bit-identical values. The coefficient half is an exact integer count of
// hundredths (every paper weight is a multiple of 0.01); the DC half is the
// same double expression evaluated in the same order everywhere. The target
// is compiled with -ffp-contract=off so the compiler cannot fuse it into an
// FMA in one call site and not another.
#ifndef LOOPMAP_CORE_APPEARANCE_INTERNAL_HAAR_SCORE_H_
#define LOOPMAP_CORE_APPEARANCE_INTERNAL_HAAR_SCORE_H_

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/appearance/haar_signature.h"

namespace loopmap::internal {

// kCentiWeights[set][channel][bin] = 100 * w_c[bin] (ALGORITHMS.md 1.4).
inline constexpr int32_t kCentiWeights[2][3][6] = {
    // kScanned: Y, I, Q.
    {{500, 83, 101, 52, 47, 30}, {1921, 126, 44, 53, 28, 14}, {3437, 36, 45, 14, 18, 27}},
    // kPainted: Y, I, Q.
    {{404, 78, 46, 42, 41, 32}, {1514, 92, 53, 26, 14, 7}, {2262, 40, 63, 25, 15, 38}},
};

inline const int32_t (&CentiWeights(HaarWeightSet set))[3][6] {
  return kCentiWeights[set == HaarWeightSet::kPainted ? 1 : 0];
}

inline int BinOfIndex(int32_t signed_index) {
  const int32_t k = signed_index < 0 ? -signed_index : signed_index;
  const int i = k / HaarSignature::kImageSize;
  const int j = k % HaarSignature::kImageSize;
  const int m = i > j ? i : j;
  return m < 5 ? m : 5;
}

// DC weights w_c[0] as doubles, Y, I, Q.
struct DcWeights {
  double y, i, q;
};
inline DcWeights DcWeightsOf(HaarWeightSet set) {
  const auto& centi = CentiWeights(set);
  return {centi[0][0] / 100.0, centi[1][0] / 100.0, centi[2][0] / 100.0};
}

// sum_c w_c[0] * |q_c - t_c|, in this exact order.
inline double DcTerm(const DcWeights& w, double q_y, double q_i, double q_q, double t_y, double t_i,
                     double t_q) {
  return w.y * std::abs(q_y - t_y) + w.i * std::abs(q_i - t_i) + w.q * std::abs(q_q - t_q);
}

// Combines the halves. Division (not * 0.01) so that an exact integer count of
// hundredths maps to the nearest double of the decimal sum.
inline double CombineScore(double dc_term, int64_t matched_centi) {
  return dc_term - static_cast<double>(matched_centi) / 100.0;
}

// Sum of centi-weights of the query coefficients that the target has with the
// same sign. Both spans sorted ascending by signed value.
template <typename T>
int64_t MatchedCentiWeight(const int32_t (&channel_centi)[6], std::span<const int32_t> query,
                           std::span<const T> target) {
  int64_t sum = 0;
  size_t a = 0, b = 0;
  while (a < query.size() && b < target.size()) {
    const int32_t q = query[a];
    const int32_t t = static_cast<int32_t>(target[b]);
    if (q < t) {
      ++a;
    } else if (t < q) {
      ++b;
    } else {
      sum += channel_centi[BinOfIndex(q)];
      ++a;
      ++b;
    }
  }
  return sum;
}

// Sum of centi-weights of all the query's coefficients: what a perfect match
// shares with it.
inline int64_t TotalCentiWeight(const int32_t (&centi)[3][6], const HaarSignature& query) {
  int64_t total = 0;
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    for (const int32_t k : query.coefficients[c]) total += centi[c][BinOfIndex(k)];
  }
  return total;
}

}  // namespace loopmap::internal

#endif  // LOOPMAP_CORE_APPEARANCE_INTERNAL_HAAR_SCORE_H_
