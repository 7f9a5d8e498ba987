#include "core/verification/descriptor_matcher.h"

#include <limits>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "opencv2/core.hpp"

namespace loopmap {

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
    cv::batchDistance(query.descriptors, candidate.descriptors, distances, orb ? CV_32S : CV_32F,
                      cv::noArray(), orb ? cv::NORM_HAMMING : cv::NORM_L2);
    if (orb) distances.convertTo(distances, CV_32F);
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
