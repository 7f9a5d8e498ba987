#include "core/engine/engine_options.h"

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace loopmap {

const char* LoopFrameworkName(LoopFramework framework) {
  switch (framework) {
    case LoopFramework::kRankBased:
      return "rank_based";
    case LoopFramework::kBayes:
      return "bayes";
  }
  return "unknown";
}

absl::Status ValidationOptions::Validate() const {
  if (uncertain_below_inliers < 0) {
    return absl::InvalidArgumentError("validation.uncertain_below_inliers must be >= 0");
  }
  if (validating_min_inliers && *validating_min_inliers < 0) {
    return absl::InvalidArgumentError("validation.validating_min_inliers must be >= 0");
  }
  if (!(expected_radius_m >= 0)) {
    return absl::InvalidArgumentError("validation.expected_radius_m must be >= 0");
  }
  if (max_attempts < 1) return absl::InvalidArgumentError("validation.max_attempts must be >= 1");
  if (!(ambiguous_alternative_m >= 0)) {
    return absl::InvalidArgumentError("validation.ambiguous_alternative_m must be >= 0");
  }
  if (!(ambiguous_inlier_ratio >= 0 && ambiguous_inlier_ratio <= 1)) {
    return absl::InvalidArgumentError("validation.ambiguous_inlier_ratio must be in [0, 1]");
  }
  if (!(radius_per_attempt > 0)) {
    return absl::InvalidArgumentError("validation.radius_per_attempt must be > 0");
  }
  if (!(laser_doubtful_correction_m >= 0)) {
    return absl::InvalidArgumentError("validation.laser_doubtful_correction_m must be >= 0");
  }
  return absl::OkStatus();
}

absl::Status QuarantineOptions::Validate() const {
  if (!(max_loop_chi2 >= 0)) {
    return absl::InvalidArgumentError("quarantine.max_loop_chi2 must be >= 0");
  }
  return absl::OkStatus();
}

absl::Status EngineOptions::Validate() const {
  LM_RETURN_IF_ERROR(haar.Validate());
  LM_RETURN_IF_ERROR(decode.Validate());
  LM_RETURN_IF_ERROR(panorama_features.Validate());
  LM_RETURN_IF_ERROR(camera_features.Validate());
  LM_RETURN_IF_ERROR(verifier.Validate());
  LM_RETURN_IF_ERROR(detection.Validate());
  LM_RETURN_IF_ERROR(proposed_loops.Validate());
  LM_RETURN_IF_ERROR(scan_odometry.Validate());
  LM_RETURN_IF_ERROR(laser.Validate());
  LM_RETURN_IF_ERROR(camera.Validate());
  LM_RETURN_IF_ERROR(planner.Validate());
  LM_RETURN_IF_ERROR(validation.Validate());
  LM_RETURN_IF_ERROR(quarantine.Validate());
  LM_RETURN_IF_ERROR(bayes.Validate());
  if (framework != LoopFramework::kRankBased && framework != LoopFramework::kBayes) {
    return absl::InvalidArgumentError("engine.framework is not a known framework");
  }
  if (bayes_retrieved < 1) return absl::InvalidArgumentError("engine.bayes_retrieved must be >= 1");
  LM_RETURN_IF_ERROR(variance.Validate());
  LM_RETURN_IF_ERROR(relaxation.Validate());
  LM_RETURN_IF_ERROR(optimizer.Validate());
  if (absl::Status status = incremental.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("engine.incremental.", status.message()));
  }
  if (backend != GraphBackend::kRelaxation && backend != GraphBackend::kBatch &&
      backend != GraphBackend::kIncremental) {
    return absl::InvalidArgumentError("engine.backend is not a known backend");
  }
  if (!(max_step_m > 0)) return absl::InvalidArgumentError("engine.max_step_m must be > 0");
  if (!(position_prior_sigmas > 0)) {
    return absl::InvalidArgumentError("engine.position_prior_sigmas must be > 0");
  }
  return absl::OkStatus();
}

}  // namespace loopmap
