#include "core/verification/perspective_verifier.h"

#include <vector>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "opencv2/calib3d.hpp"

namespace loopmap {
namespace {

int MinimalSample(PerspectiveModel model) {
  return model == PerspectiveModel::kFundamental ? 8 : 4;
}

}  // namespace

absl::Status PerspectiveVerifierOptions::Validate() const {
  LM_RETURN_IF_ERROR(match.Validate());
  if (model != PerspectiveModel::kFundamental && model != PerspectiveModel::kHomography) {
    return absl::InvalidArgumentError("PerspectiveVerifierOptions.model is not a known enumerator");
  }
  if (!(ransac_threshold_px > 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PerspectiveVerifierOptions.ransac_threshold_px must be > 0, got %g", ransac_threshold_px));
  }
  if (!(confidence > 0.0 && confidence < 1.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PerspectiveVerifierOptions.confidence must be in (0, 1), got %g", confidence));
  }
  if (ransac != PerspectiveRansac::kClassic && ransac != PerspectiveRansac::kUsac) {
    return absl::InvalidArgumentError(
        "PerspectiveVerifierOptions.ransac is not a known enumerator");
  }
  if (max_iterations < 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PerspectiveVerifierOptions.max_iterations must be >= 1, got %d", max_iterations));
  }
  if (min_inliers < MinimalSample(model)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PerspectiveVerifierOptions.min_inliers must be >= %d for this model, got %d",
        MinimalSample(model), min_inliers));
  }
  if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PerspectiveVerifierOptions.min_inlier_ratio must be in [0, 1], got %g", min_inlier_ratio));
  }
  return absl::OkStatus();
}

absl::StatusOr<PerspectiveVerification> VerifyPerspective(
    const ImageFeatures& query, const ImageFeatures& candidate,
    const PerspectiveVerifierOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  LM_ASSIGN_OR_RETURN(std::vector<FeatureMatch> matches,
                      MatchFeatures(query, candidate, options.match));
  PerspectiveVerification result;
  result.matches = static_cast<int>(matches.size());
  const int minimal = MinimalSample(options.model);
  if (result.matches < std::max(minimal, options.min_inliers)) {
    result.reason = absl::StrFormat("rejected: %d matches < %d needed", result.matches,
                                    std::max(minimal, options.min_inliers));
    return result;
  }
  std::vector<cv::Point2f> points_q, points_c;
  points_q.reserve(matches.size());
  points_c.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    points_q.emplace_back(query.keypoints[m.query_index].u, query.keypoints[m.query_index].v);
    points_c.emplace_back(candidate.keypoints[m.candidate_index].u,
                          candidate.keypoints[m.candidate_index].v);
  }
  cv::Mat mask;
  cv::Mat model;
  const bool usac = options.ransac == PerspectiveRansac::kUsac;
  try {
    if (options.model == PerspectiveModel::kFundamental) {
      // F maps candidate points to epipolar lines in the query: x_q^T F x_c.
      model = cv::findFundamentalMat(points_c, points_q, usac ? cv::USAC_DEFAULT : cv::FM_RANSAC,
                                     options.ransac_threshold_px, options.confidence,
                                     options.max_iterations, mask);
    } else {
      model = cv::findHomography(points_c, points_q, usac ? cv::USAC_DEFAULT : cv::RANSAC,
                                 options.ransac_threshold_px, mask, options.max_iterations,
                                 options.confidence);
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(
        absl::StrFormat("RANSAC failed on %d matches: %s", result.matches, e.what()));
  }
  // findFundamentalMat may return several stacked 3x3 solutions; keep the
  // first (the RANSAC winner), as its mask describes.
  if (model.rows >= 3 && model.cols == 3 && !mask.empty()) {
    result.inliers = cv::countNonZero(mask);
    cv::Mat m64;
    model.rowRange(0, 3).convertTo(m64, CV_64F);
    for (int i = 0; i < 9; ++i) result.model[i] = m64.at<double>(i / 3, i % 3);
  }
  result.inlier_ratio = static_cast<double>(result.inliers) / result.matches;
  if (result.inliers < options.min_inliers) {
    result.reason = absl::StrFormat("rejected: %d inliers < %d (of %d matches)", result.inliers,
                                    options.min_inliers, result.matches);
  } else if (result.inlier_ratio < options.min_inlier_ratio) {
    result.reason = absl::StrFormat("rejected: inlier ratio %.3f < %.3f (%d of %d matches)",
                                    result.inlier_ratio, options.min_inlier_ratio, result.inliers,
                                    result.matches);
  } else {
    result.accepted = true;
    result.reason =
        absl::StrFormat("accepted: %d inliers of %d matches", result.inliers, result.matches);
  }
  return result;
}

}  // namespace loopmap
