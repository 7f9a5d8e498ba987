#include "core/verification/descriptor_matcher.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "opencv2/core.hpp"

namespace loopmap {
namespace {

// Hamming distances between 32-byte ORB descriptors, as XOR + popcount over
// four 64-bit words, straight into the float matrix the ratio test reads.
// cv::batchDistance computes the same numbers, but calls a traced,
// parallel_for-wrapped kernel per pair, several times slower than this loop
// on 500 x 500 descriptors (no benchmark isolates the matcher;
// bench/camera_detection_bench times the verification it is part of).
[[gnu::always_inline]] inline void OrbDistancesImpl(const cv::Mat& query, const cv::Mat& candidate,
                                                    cv::Mat& distances) {
  distances.create(query.rows, candidate.rows, CV_32F);
  std::vector<uint64_t> words(static_cast<size_t>(candidate.rows) * 4);
  for (int c = 0; c < candidate.rows; ++c) {
    std::memcpy(&words[static_cast<size_t>(c) * 4], candidate.ptr<uint8_t>(c), 32);
  }
  for (int q = 0; q < query.rows; ++q) {
    uint64_t a[4];
    std::memcpy(a, query.ptr<uint8_t>(q), 32);
    float* row = distances.ptr<float>(q);
    const uint64_t* b = words.data();
    for (int c = 0; c < candidate.rows; ++c, b += 4) {
      row[c] = static_cast<float>(std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) +
                                  std::popcount(a[2] ^ b[2]) + std::popcount(a[3] ^ b[3]));
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Debian's x86-64 baseline does not assume POPCNT, so the instruction is used
// only where the CPU reports it. (A plain runtime branch rather than an ifunc:
// ifunc resolvers run before sanitizer runtimes start and crash them.)
__attribute__((target("popcnt"))) void OrbDistancesPopcnt(const cv::Mat& query,
                                                          const cv::Mat& candidate,
                                                          cv::Mat& distances) {
  OrbDistancesImpl(query, candidate, distances);
}
#endif

void OrbDistances(const cv::Mat& query, const cv::Mat& candidate, cv::Mat& distances) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool has_popcnt = __builtin_cpu_supports("popcnt");
  if (has_popcnt) return OrbDistancesPopcnt(query, candidate, distances);
#endif
  OrbDistancesImpl(query, candidate, distances);
}

}  // namespace

absl::Status MatchOptions::Validate() const {
  if (!(ratio > 0.0 && ratio <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("MatchOptions.ratio must be in (0, 1], got ", ratio));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<FeatureMatch>> MatchFeatures(const ImageFeatures& query,
                                                        const ImageFeatures& candidate,
                                                        const MatchOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  if (query.kind != candidate.kind) {
    return absl::InvalidArgumentError(absl::StrCat("cannot match descriptor kind ",
                                                   static_cast<int>(query.kind), " against kind ",
                                                   static_cast<int>(candidate.kind)));
  }
  if (absl::Status s = ValidateImageFeatures(query); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("query features: ", s.message()));
  }
  if (absl::Status s = ValidateImageFeatures(candidate); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("candidate features: ", s.message()));
  }
  std::vector<FeatureMatch> matches;
  const int num_query = query.descriptors.rows, num_candidate = candidate.descriptors.rows;
  if (num_query == 0 || num_candidate < 2) return matches;

  // Full distance matrix: num_query x num_candidate.
  cv::Mat distances;
  try {
    const bool orb = query.kind == DescriptorKind::kOrb;
    if (orb && query.descriptors.cols == 32 && candidate.descriptors.cols == 32 &&
        query.descriptors.type() == CV_8U && candidate.descriptors.type() == CV_8U) {
      OrbDistances(query.descriptors, candidate.descriptors, distances);
    } else {
      cv::batchDistance(query.descriptors, candidate.descriptors, distances, orb ? CV_32S : CV_32F,
                        cv::noArray(), orb ? cv::NORM_HAMMING : cv::NORM_L2);
      if (orb) distances.convertTo(distances, CV_32F);
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("descriptor distance computation failed for ",
                                            num_query, " x ", num_candidate,
                                            " descriptors: ", e.what()));
  }

  std::vector<int> best_query_of_candidate;
  if (options.mutual_check) {
    best_query_of_candidate.assign(num_candidate, -1);
    std::vector<float> best(num_candidate, std::numeric_limits<float>::infinity());
    for (int q = 0; q < num_query; ++q) {
      const float* row = distances.ptr<float>(q);
      for (int c = 0; c < num_candidate; ++c) {
        if (row[c] < best[c]) {
          best[c] = row[c];
          best_query_of_candidate[c] = q;
        }
      }
    }
  }

  for (int q = 0; q < num_query; ++q) {
    const float* row = distances.ptr<float>(q);
    int best_index = -1;
    float best = std::numeric_limits<float>::infinity();
    float second = std::numeric_limits<float>::infinity();
    for (int c = 0; c < num_candidate; ++c) {
      if (row[c] < best) {
        second = best;
        best = row[c];
        best_index = c;
      } else if (row[c] < second) {
        second = row[c];
      }
    }
    // Strict inequality: two equally near candidates are ambiguous.
    if (!(best < options.ratio * second)) continue;
    if (options.mutual_check && best_query_of_candidate[best_index] != q) continue;
    matches.push_back({q, best_index, best});
  }
  return matches;
}

}  // namespace loopmap
