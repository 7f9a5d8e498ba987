#include "core/engine/prepare_keyframe.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/appearance/image_codec.h"

namespace loopmap {
namespace {

std::string Who(const KeyframeInput& input) {
  return absl::StrFormat("keyframe %d of robot \"%s\"", input.seq, input.robot_id);
}

absl::Status FieldError(const KeyframeInput& input, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrFormat("%s: %s", Who(input), what));
}

absl::Status CheckFinite(const KeyframeInput& input, const char* field, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return FieldError(input, absl::StrFormat("%s is %s", field, std::isnan(value) ? "NaN" : "inf"));
}

}  // namespace

absl::Status ValidateKeyframeInput(const KeyframeInput& input, const EngineOptions& options) {
  if (input.map.empty()) return FieldError(input, "map is empty");
  if (input.robot_id.empty()) return FieldError(input, "robot_id is empty");
  if (input.seq < 0) return FieldError(input, "seq is negative");
  LM_RETURN_IF_ERROR(CheckFinite(input, "stamp", input.stamp));
  LM_RETURN_IF_ERROR(CheckFinite(input, "odometry.x", input.T_odom_robot.x));
  LM_RETURN_IF_ERROR(CheckFinite(input, "odometry.y", input.T_odom_robot.y));
  LM_RETURN_IF_ERROR(CheckFinite(input, "odometry.theta", input.T_odom_robot.theta));
  if (!input.odometry_covariance.empty()) {
    if (input.odometry_covariance.size() != 9) {
      return FieldError(input, absl::StrFormat("odometry_covariance has %d values, want 9",
                                               input.odometry_covariance.size()));
    }
    for (size_t i = 0; i < 9; ++i) {
      const double c = input.odometry_covariance[i];
      if (!std::isfinite(c)) {
        return FieldError(input, absl::StrFormat("odometry_covariance[%d] is not finite", i));
      }
      if (i % 4 == 0 && (c < 0 || c > 1e6)) {
        return FieldError(
            input, absl::StrFormat("odometry_covariance[%d] = %g is negative or huge", i, c));
      }
    }
  }
  if (input.image.size() > options.decode.max_bytes) {
    return FieldError(input, absl::StrFormat("image is %d bytes, over the limit of %d",
                                             input.image.size(), options.decode.max_bytes));
  }
  for (size_t i = 0; i < input.depth.size(); ++i) {
    // 0 and +inf mean "no return"; NaN and negative ranges are bugs upstream.
    if (std::isnan(input.depth[i]))
      return FieldError(input, absl::StrFormat("depth[%d] is NaN", i));
    if (input.depth[i] < 0)
      return FieldError(input, absl::StrFormat("depth[%d] = %g is negative", i, input.depth[i]));
  }
  if (!input.scan_ranges.empty()) {
    LM_RETURN_IF_ERROR(CheckFinite(input, "scan.angle_min", input.scan_angle_min));
    LM_RETURN_IF_ERROR(CheckFinite(input, "scan.angle_increment", input.scan_angle_increment));
    if (input.scan_angle_increment == 0 ||
        std::abs(input.scan_angle_increment) * input.scan_ranges.size() > 2 * 3.1416) {
      return FieldError(input, "scan.angle_increment must be non-zero and cover at most 360 deg");
    }
    for (size_t i = 0; i < input.scan_ranges.size(); ++i) {
      if (std::isnan(input.scan_ranges[i])) {
        return FieldError(input, absl::StrFormat("scan.ranges[%d] is NaN", i));
      }
    }
  }
  for (size_t i = 0; i < input.proposed_loops.size(); ++i) {
    const ProposedLoop& loop = input.proposed_loops[i];
    const std::string field = absl::StrFormat("proposed_loops[%d]", i);
    if (loop.matched_node.has_value() == loop.matched_stamp.has_value()) {
      return FieldError(input, field + ": set exactly one of matched_node and matched_stamp");
    }
    if (loop.matched_node && *loop.matched_node < 0) {
      return FieldError(input, field + ".matched_node is negative");
    }
    if (loop.matched_stamp && !std::isfinite(*loop.matched_stamp)) {
      return FieldError(input, field + ".matched_stamp is not finite");
    }
    if (!std::isfinite(loop.T_matched_query.x) || !std::isfinite(loop.T_matched_query.y) ||
        !std::isfinite(loop.T_matched_query.theta)) {
      return FieldError(input, field + ".relative_pose is not finite");
    }
    for (int k = 0; k < 9; ++k) {
      if (!std::isfinite(loop.covariance[k])) {
        return FieldError(input, absl::StrFormat("%s.covariance[%d] is not finite", field, k));
      }
    }
    for (int d = 0; d < 3; ++d) {
      const double c = loop.covariance[4 * d];
      if (!(c > 0) || c > 1e6) {
        return FieldError(
            input, absl::StrFormat("%s.covariance[%d] = %g must be in (0, 1e6]", field, 4 * d, c));
      }
    }
    if (!std::isfinite(loop.score)) return FieldError(input, field + ".score is not finite");
  }
  if (input.position_prior) {
    LM_RETURN_IF_ERROR(CheckFinite(input, "position_prior.x", input.position_prior->x));
    LM_RETURN_IF_ERROR(CheckFinite(input, "position_prior.y", input.position_prior->y));
    if (!(input.position_prior->sigma_m > 0) || !std::isfinite(input.position_prior->sigma_m)) {
      return FieldError(input, "position_prior.sigma_m must be finite and > 0");
    }
  }
  for (size_t i = 0; i < input.frontier_headings.size(); ++i) {
    if (!std::isfinite(input.frontier_headings[i])) {
      return FieldError(input, absl::StrFormat("frontier_headings[%d] is not finite", i));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<PreparedKeyframe> PrepareKeyframe(KeyframeInput input,
                                                 const EngineOptions& options) {
  LM_RETURN_IF_ERROR(ValidateKeyframeInput(input, options));
  PreparedKeyframe prepared;
  if (!input.image.empty() || input.panoramic) {
    absl::StatusOr<cv::Mat> image = DecodeImage(input.image, options.decode);
    if (!image.ok()) return FieldError(input, absl::StrCat("image: ", image.status().message()));
    if (!input.depth.empty() && static_cast<int>(input.depth.size()) != image->cols) {
      return FieldError(input, absl::StrFormat("depth has %d values but the image has %d columns",
                                               input.depth.size(), image->cols));
    }
    absl::StatusOr<ImageFeatures> features = ExtractFeatures(
        *image, input.panoramic ? options.panorama_features : options.camera_features);
    if (!features.ok()) {
      return FieldError(input, absl::StrCat("image: ", features.status().message()));
    }
    prepared.image = *std::move(image);
    prepared.features = *std::move(features);
  }
  if (!input.scan_ranges.empty()) {
    absl::StatusOr<ScanContext> context =
        MakeScanContext(input.scan_angle_min, input.scan_angle_increment, input.scan_ranges,
                        options.laser.descriptor);
    if (!context.ok()) return FieldError(input, absl::StrCat("scan: ", context.status().message()));
    prepared.scan_context = *std::move(context);
    prepared.scan_points =
        ScanToPoints(input.scan_angle_min, input.scan_angle_increment, input.scan_ranges);
  }
  prepared.input = std::move(input);
  return prepared;
}

}  // namespace loopmap
