#include "core/appearance/haar_signature.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <span>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/appearance/internal/haar_score.h"
#include "opencv2/core.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap {
namespace {

constexpr int kN = HaarSignature::kImageSize;
constexpr int kMaxDetail = HaarSignature::kNumCoefficients - 1;
constexpr uint8_t kEncodingVersion = 1;
// Coefficients below this magnitude are float rounding noise (resampling a flat
// image leaves ~1e-7 per pixel) of a mathematically zero coefficient, and
// their sign is meaningless, so they are never kept. Real 8-bit content is far
// above it: one grey level on one pixel alone gives 0.5/255 ~ 2e-3.
constexpr double kZeroCoefficient = 1e-4;

using Plane = std::vector<double>;  // kN x kN, row-major.

// In-place orthonormal 1-D Haar transform of `n` values spaced `stride` apart:
// pairs (a, b) become (a+b)/sqrt2 in the first half and (a-b)/sqrt2 in the
// second, recursing on the first half.
void Haar1D(double* data, int stride, double* scratch) {
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0);
  for (int h = kN; h > 1; h /= 2) {
    const int half = h / 2;
    for (int k = 0; k < half; ++k) {
      const double a = data[(2 * k) * stride];
      const double b = data[(2 * k + 1) * stride];
      scratch[k] = (a + b) * inv_sqrt2;
      scratch[half + k] = (a - b) * inv_sqrt2;
    }
    for (int k = 0; k < h; ++k) data[k * stride] = scratch[k];
  }
}

// Standard decomposition: the full 1-D transform on every row, then on every
// column (ALGORITHMS.md 1.2; the paper and Lui & Jarvis both use it).
void StandardHaar2D(Plane& plane) {
  double scratch[kN];
  for (int i = 0; i < kN; ++i) Haar1D(plane.data() + i * kN, 1, scratch);
  for (int j = 0; j < kN; ++j) Haar1D(plane.data() + j, kN, scratch);
}

std::vector<int32_t> LargestCoefficients(const Plane& plane, int m) {
  std::vector<int32_t> order(kMaxDetail);
  std::iota(order.begin(), order.end(), 1);  // Skips the DC at 0.
  const auto larger = [&plane](int32_t a, int32_t b) {
    const double ma = std::abs(plane[a]), mb = std::abs(plane[b]);
    return ma != mb ? ma > mb : a < b;
  };
  const size_t keep = std::min<size_t>(m, order.size());
  std::nth_element(order.begin(), order.begin() + keep, order.end(), larger);
  std::vector<int32_t> kept;
  kept.reserve(keep);
  for (size_t n = 0; n < keep; ++n) {
    const int32_t k = order[n];
    if (std::abs(plane[k]) <= kZeroCoefficient) continue;
    kept.push_back(plane[k] > 0 ? k : -k);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

[[noreturn]] void DieInvalid(const char* what, const absl::Status& status) {
  std::fprintf(stderr, "loopmap: %s called with an invalid HaarSignature: %s\n", what,
               status.ToString().c_str());
  std::abort();
}

// Little-endian writers/readers; the encoding must not depend on the host.
void PutU16(std::string& out, uint16_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>(v >> 8));
}
void PutU64(std::string& out, uint64_t v) {
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
}
uint16_t GetU16(const unsigned char* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint64_t GetU64(const unsigned char* p) {
  uint64_t v = 0;
  for (int b = 0; b < 8; ++b) v |= static_cast<uint64_t>(p[b]) << (8 * b);
  return v;
}

}  // namespace

absl::Status HaarOptions::Validate() const {
  if (coefficients_per_channel < 1 || coefficients_per_channel > kMaxDetail) {
    return absl::InvalidArgumentError(
        absl::StrCat("HaarOptions.coefficients_per_channel must be in [1, ", kMaxDetail, "], got ",
                     coefficients_per_channel));
  }
  if (weight_set != HaarWeightSet::kScanned && weight_set != HaarWeightSet::kPainted) {
    return absl::InvalidArgumentError(
        absl::StrCat("HaarOptions.weight_set has unknown value ", static_cast<int>(weight_set)));
  }
  return absl::OkStatus();
}

absl::StatusOr<HaarSignature> ComputeHaarSignature(const cv::Mat& bgr, const HaarOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (bgr.empty()) return absl::InvalidArgumentError("ComputeHaarSignature: image is empty");
  if (bgr.type() != CV_8UC3) {
    return absl::InvalidArgumentError(
        absl::StrCat("ComputeHaarSignature: image must be 8-bit BGR (CV_8UC3), got type ",
                     bgr.type(), " with ", bgr.channels(), " channels"));
  }

  cv::Mat small;
  try {
    cv::Mat unit;
    bgr.convertTo(unit, CV_32FC3, 1.0 / 255.0);
    // Area averaging when shrinking avoids aliasing fine texture into the
    // coarse coefficients that dominate the score.
    const bool shrinking = bgr.cols >= kN && bgr.rows >= kN;
    cv::resize(unit, small, cv::Size(kN, kN), 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("ComputeHaarSignature: OpenCV failed: ", e.what()));
  }

  std::array<Plane, 3> yiq;
  for (Plane& p : yiq) p.resize(HaarSignature::kNumCoefficients);
  for (int i = 0; i < kN; ++i) {
    const cv::Vec3f* row = small.ptr<cv::Vec3f>(i);
    for (int j = 0; j < kN; ++j) {
      const double b = row[j][0], g = row[j][1], r = row[j][2];
      const int k = i * kN + j;
      yiq[kHaarY][k] = 0.299 * r + 0.587 * g + 0.114 * b;
      yiq[kHaarI][k] = 0.596 * r - 0.275 * g - 0.321 * b;
      yiq[kHaarQ][k] = 0.212 * r - 0.523 * g + 0.311 * b;
    }
  }

  HaarSignature signature;
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    StandardHaar2D(yiq[c]);
    // Orthonormal rows then columns leave sum/128 at (0,0); /128 again is the mean.
    signature.average[c] = yiq[c][0] / kN;
    signature.coefficients[c] = LargestCoefficients(yiq[c], options.coefficients_per_channel);
  }
  return signature;
}

absl::Status ValidateHaarSignature(const HaarSignature& signature) {
  static constexpr const char* kNames[] = {"Y", "I", "Q"};
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    const double avg = signature.average[c];
    if (!std::isfinite(avg) || std::abs(avg) > 1.0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "Haar signature average %s = %g is not a finite value in [-1, 1]", kNames[c], avg));
    }
    const std::vector<int32_t>& coefs = signature.coefficients[c];
    if (coefs.size() > static_cast<size_t>(kMaxDetail)) {
      return absl::InvalidArgumentError(absl::StrCat("Haar signature channel ", kNames[c], " has ",
                                                     coefs.size(), " coefficients"));
    }
    for (size_t n = 0; n < coefs.size(); ++n) {
      const int32_t k = coefs[n];
      if (k == 0 || k < -kMaxDetail || k > kMaxDetail) {
        return absl::InvalidArgumentError(absl::StrCat("Haar signature channel ", kNames[c],
                                                       " coefficient ", n, " has index ", k,
                                                       ", outside [-16383, -1] u [1, 16383]"));
      }
      if (n > 0 && coefs[n - 1] >= k) {
        return absl::InvalidArgumentError(absl::StrCat(
            "Haar signature channel ", kNames[c], " coefficients are not strictly ascending at ", n,
            " (", coefs[n - 1], " then ", k, ")"));
      }
    }
    // Sorted by signed value, -k and +k are both present iff binary search finds both.
    for (const int32_t k : coefs) {
      if (k < 0 && std::binary_search(coefs.begin(), coefs.end(), -k)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "Haar signature channel ", kNames[c], " has coefficient ", -k, " with both signs"));
      }
    }
  }
  return absl::OkStatus();
}

int HaarBin(int32_t signed_index) { return internal::BinOfIndex(signed_index); }

double HaarWeight(HaarWeightSet weight_set, int channel, int bin) {
  return internal::CentiWeights(weight_set)[channel][bin] / 100.0;
}

double HaarScore(const HaarSignature& query, const HaarSignature& target,
                 HaarWeightSet weight_set) {
  const auto& centi = internal::CentiWeights(weight_set);
  const double dc =
      internal::DcTerm(internal::DcWeightsOf(weight_set), query.average[0], query.average[1],
                       query.average[2], target.average[0], target.average[1], target.average[2]);
  int64_t matched = 0;
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    matched += internal::MatchedCentiWeight<int32_t>(centi[c], query.coefficients[c],
                                                     target.coefficients[c]);
  }
  return internal::CombineScore(dc, matched);
}

double HaarBestPossibleScore(const HaarSignature& query, HaarWeightSet weight_set) {
  return internal::CombineScore(
      0.0, internal::TotalCentiWeight(internal::CentiWeights(weight_set), query));
}

double HaarMinimumPossibleScore(int coefficients_per_channel, HaarWeightSet weight_set) {
  // Positions per bin over the 128x128 grid without the DC: 3, 5, 7, 9, rest.
  constexpr int kBinSize[6] = {0, 3, 5, 7, 9, kMaxDetail - 24};
  const auto& centi = internal::CentiWeights(weight_set);
  int64_t total = 0;
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    // Greedy over bins by descending weight is optimal: the budget is a count.
    std::array<int, 5> bins = {1, 2, 3, 4, 5};
    std::sort(bins.begin(), bins.end(), [&](int a, int b) { return centi[c][a] > centi[c][b]; });
    int left = std::min(coefficients_per_channel, kMaxDetail);
    for (const int bin : bins) {
      const int take = std::min(left, kBinSize[bin]);
      total += static_cast<int64_t>(take) * centi[c][bin];
      left -= take;
    }
  }
  return internal::CombineScore(0.0, total);
}

std::string EncodeHaarSignature(const HaarSignature& signature) {
  if (absl::Status s = ValidateHaarSignature(signature); !s.ok()) {
    DieInvalid("EncodeHaarSignature", s);
  }
  std::string out;
  size_t size = 1 + 8 * 3;
  for (const auto& coefs : signature.coefficients) size += 2 + 2 * coefs.size();
  out.reserve(size);
  out.push_back(static_cast<char>(kEncodingVersion));
  for (const double avg : signature.average) PutU64(out, std::bit_cast<uint64_t>(avg));
  for (const auto& coefs : signature.coefficients) {
    PutU16(out, static_cast<uint16_t>(coefs.size()));
    for (const int32_t k : coefs) PutU16(out, static_cast<uint16_t>(static_cast<int16_t>(k)));
  }
  return out;
}

absl::StatusOr<HaarSignature> DecodeHaarSignature(std::string_view bytes) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t size = bytes.size();
  if (size < 1) return absl::DataLossError("Haar signature blob is empty");
  if (p[0] != kEncodingVersion) {
    return absl::DataLossError(absl::StrCat("Haar signature blob has unknown version ",
                                            static_cast<int>(p[0]), " (expected ",
                                            static_cast<int>(kEncodingVersion), ")"));
  }
  size_t pos = 1;
  HaarSignature signature;
  if (size < pos + 24) {
    return absl::DataLossError(
        absl::StrCat("Haar signature blob is truncated: ", size, " bytes, averages need 25"));
  }
  for (double& avg : signature.average) {
    avg = std::bit_cast<double>(GetU64(p + pos));
    pos += 8;
  }
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    if (size < pos + 2) {
      return absl::DataLossError(absl::StrCat("Haar signature blob is truncated at channel ", c,
                                              " count (", size, " bytes)"));
    }
    const uint16_t count = GetU16(p + pos);
    pos += 2;
    if (size < pos + 2 * size_t{count}) {
      return absl::DataLossError(absl::StrCat("Haar signature blob is truncated: channel ", c,
                                              " declares ", count, " coefficients but only ",
                                              size - pos, " bytes remain"));
    }
    std::vector<int32_t>& coefs = signature.coefficients[c];
    coefs.resize(count);
    for (int32_t& k : coefs) {
      k = static_cast<int16_t>(GetU16(p + pos));
      pos += 2;
    }
  }
  if (pos != size) {
    return absl::DataLossError(
        absl::StrCat("Haar signature blob has ", size - pos, " trailing bytes after ", pos));
  }
  if (absl::Status s = ValidateHaarSignature(signature); !s.ok()) {
    return absl::DataLossError(absl::StrCat("Haar signature blob is corrupt: ", s.message()));
  }
  return signature;
}

}  // namespace loopmap
