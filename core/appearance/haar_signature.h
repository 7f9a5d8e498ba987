// Haar wavelet image signatures (Jacobs, Finkelstein & Salesin, "Fast
// Multiresolution Image Querying", SIGGRAPH 1995), as used by Lui & Jarvis for
// appearance-based loop-closure candidates. See ALGORITHMS.md section 1.
//
// A signature is a pure value computed from an image: the mean of each YIQ
// channel plus, per channel, the positions and signs of the m largest detail
// coefficients of a standard 2-D Haar decomposition of the 128x128 image. It
// is deterministic: the same pixels give the same signature bit for bit.
//
// Score convention (stated once, used everywhere in loopmap): the raw
// subtractive score of ALGORITHMS.md 1.4, LOWER means MORE similar, and it is
// asymmetric (only the query's coefficients count):
//
//   score(Q, T) = sum_c w_c[0] * |avg_c(Q) - avg_c(T)|
//               - sum_c sum_{k in sig_c(Q), sign_Q(k) = sign_T(k)} w_c[bin(k)]
//   bin(i, j)   = min(max(i, j), 5)
//
// Calibrating T_S. The paper's T_S = -200 is unreachable with the published
// weights: the most negative score any query can reach (zero DC difference,
// every kept coefficient matched in the heaviest bins available) is
//   scanned: -46.63 at m = 40, -60.83 at m = 60;
//   painted: -42.51 at m = 40, -57.91 at m = 60
// (HaarMinimumPossibleScore computes these). Thresholds should therefore be
// expressed relative to the query's own best score, HaarBestPossibleScore(q),
// which is what score(q, q) evaluates to.
//
// Thread-safety: all functions here are pure and safe to call concurrently.
#ifndef LOOPMAP_CORE_APPEARANCE_HAAR_SIGNATURE_H_
#define LOOPMAP_CORE_APPEARANCE_HAAR_SIGNATURE_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

// The two weight tables of the paper (ALGORITHMS.md 1.4). kScanned was tuned
// for scanned photographs queried against photographs, the closer analogue of
// robot images matched against robot images.
enum class HaarWeightSet {
  kScanned,
  kPainted,
};

struct HaarOptions {
  // Kept detail coefficients per channel (m). Default 60, the value Lui &
  // Jarvis and the paper's "painted" experiments use; imgSeek-style systems use
  // 40. Larger m discriminates more and makes scores more negative, at the cost
  // of 3*m index postings per node and proportionally slower queries.
  int coefficients_per_channel = 60;

  // Weights the caller intends to score with. Computing a signature does not
  // depend on it; it travels here so one options struct configures both.
  HaarWeightSet weight_set = HaarWeightSet::kScanned;

  // INVALID_ARGUMENT unless 1 <= coefficients_per_channel <= 16383 and
  // weight_set is a known enumerator.
  absl::Status Validate() const;
};

// Channel order of every per-channel array below.
enum HaarChannel : int { kHaarY = 0, kHaarI = 1, kHaarQ = 2 };

struct HaarSignature {
  // Every image is resampled to this square size before the transform. It is
  // a constant rather than an option because the coefficient index space, the
  // bin function, the encoding and the index all assume it; changing it would
  // make every stored signature incomparable.
  static constexpr int kImageSize = 128;
  static constexpr int kNumCoefficients = kImageSize * kImageSize;
  static constexpr int kNumChannels = 3;

  // Mean of each channel with RGB mapped to [0,1] before the YIQ transform, so
  // Y is in [0,1], I in [-0.596, 0.596] and Q in [-0.523, 0.523].
  std::array<double, kNumChannels> average = {0.0, 0.0, 0.0};

  // Per channel, the kept coefficients as signed linear indices: +k or -k for
  // a positive or negative coefficient at row i, column j, k = i*128 + j.
  // k is never 0 (the DC is in `average`). Sorted ascending by signed value,
  // no coefficient twice. Holds m entries, fewer only if the image has fewer
  // than m non-zero detail coefficients (e.g. a flat image).
  std::array<std::vector<int32_t>, kNumChannels> coefficients;

  friend bool operator==(const HaarSignature&, const HaarSignature&) = default;
};

// Computes the signature of an 8-bit BGR image (CV_8UC3, any size). The image
// is resized to 128x128 ignoring aspect ratio (area interpolation when
// shrinking), mapped to [0,1], converted to YIQ and transformed with the
// standard 2-D Haar decomposition using orthonormal 1/sqrt(2) steps; the m
// largest |coefficient| per channel, excluding the DC, are kept (ties go to
// the smaller index, for determinism).
// INVALID_ARGUMENT for an empty or non-CV_8UC3 image or invalid options.
absl::StatusOr<HaarSignature> ComputeHaarSignature(const cv::Mat& bgr, const HaarOptions& options);

// OK iff `signature` satisfies every invariant documented on HaarSignature
// (finite averages with |average| <= 1, indices in range, non-zero, strictly
// ascending, no coefficient with both signs). INVALID_ARGUMENT otherwise,
// naming the channel and position.
absl::Status ValidateHaarSignature(const HaarSignature& signature);

// bin(i, j) = min(max(i, j), 5) of linear index k = i*128 + j (sign ignored).
int HaarBin(int32_t signed_index);

// Weight w_c[bin] of the paper's table; channel in [0,3), bin in [0,6).
// Every weight is a multiple of 0.01, which lets scores be accumulated
// exactly in integer hundredths.
double HaarWeight(HaarWeightSet weight_set, int channel, int bin);

// The raw subtractive score above; lower = more similar. Both signatures must
// satisfy ValidateHaarSignature (programmer error otherwise).
double HaarScore(const HaarSignature& query, const HaarSignature& target, HaarWeightSet weight_set);

// score(query, query) = -(sum of the weights of the query's coefficients): the
// best score any target can reach against this query. Detectors can express
// T_S relative to it, e.g. accept when score <= 0.4 * HaarBestPossibleScore(q).
double HaarBestPossibleScore(const HaarSignature& query, HaarWeightSet weight_set);

// Lower bound of score over all possible queries with m coefficients per
// channel (-60.83 for m = 60 scanned); see the calibration note above.
double HaarMinimumPossibleScore(int coefficients_per_channel, HaarWeightSet weight_set);

// Compact little-endian binary form, for persisting a signature (e.g. in a
// SQLite blob) and rebuilding the index at start-up:
//   u8 version (=1); 3 x f64 average (Y, I, Q);
//   3 x { u16 count; count x i16 signed index }.
// 391 bytes at m = 60.
std::string EncodeHaarSignature(const HaarSignature& signature);

// Inverse of EncodeHaarSignature. DATA_LOSS, naming the problem, for an unknown
// version, a wrong length, or content that violates the signature invariants.
absl::StatusOr<HaarSignature> DecodeHaarSignature(std::string_view bytes);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_HAAR_SIGNATURE_H_
