#include "core/engine/active_validation.h"

#include <limits>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/engine/closure_reregistration.h"
#include "core/engine/graph_correction.h"

namespace loopmap::engine_internal {
namespace {

// Detection with the pose gates off, so that a match contradicting the
// pending closure can show: with the closure applied the robot's estimate
// sits at the matched place, and gates around it would only admit agreement.
EngineOptions LookEverywhere(const EngineOptions& options) {
  EngineOptions relaxed = options;
  constexpr double kEverywhere = std::numeric_limits<double>::infinity();
  relaxed.detection.gate_min_radius_m = kEverywhere;
  relaxed.detection.max_selection_distance_m = kEverywhere;
  relaxed.camera.gate_min_radius_m = kEverywhere;
  relaxed.laser.gate_min_radius_m = kEverywhere;
  relaxed.laser.max_mahalanobis_sq = kEverywhere;
  return relaxed;
}

}  // namespace

// Why a closure needs validation, or nullopt when it does not.
std::optional<std::string> Doubt(const MapState& state, const ClosureChoice& choice,
                                 const std::vector<CandidateAudit>& audit, const Pose2& estimate,
                                 const ValidationOptions& options) {
  const ClosureEvidence& evidence = choice.accepted.evidence;
  if (choice.detector == ClosureDetector::kLaser) {
    if (options.laser_doubtful_correction_m <= 0) return std::nullopt;
    const Pose2& matched =
        state.graph().nodes[static_cast<size_t>(choice.accepted.matched.value())].T_world_node;
    const double correction = Distance(Compose(matched, evidence.T_matched_query), estimate);
    if (correction <= options.laser_doubtful_correction_m) return std::nullopt;
    return absl::StrFormat("it moves the robot %.2f m > %.2f m", correction,
                           options.laser_doubtful_correction_m);
  }
  if (choice.detector == ClosureDetector::kProposed) {
    if (evidence.appearance_score >= options.proposed_uncertain_below_score) return std::nullopt;
    return absl::StrFormat("robot score %.2f < %.2f", evidence.appearance_score,
                           options.proposed_uncertain_below_score);
  }
  const bool image =
      choice.detector == ClosureDetector::kRankBased || choice.detector == ClosureDetector::kBow;
  if (!image) return std::nullopt;
  if (evidence.inliers < options.uncertain_below_inliers) {
    return absl::StrFormat("%d inliers < %d", evidence.inliers, options.uncertain_below_inliers);
  }
  if (options.doubtful_correction_m > 0 && evidence.distance_m > options.doubtful_correction_m) {
    return absl::StrFormat("it moves the robot %.2f m > %.2f m", evidence.distance_m,
                           options.doubtful_correction_m);
  }
  if (options.ambiguous_alternative_m <= 0) return std::nullopt;
  const Pose2& chosen =
      state.graph().nodes[static_cast<size_t>(choice.accepted.matched.value())].T_world_node;
  for (const CandidateAudit& other : audit) {
    if (other.stage != AuditStage::kSelection || other.outcome != AuditOutcome::kNotSelected)
      continue;
    if (other.inliers < options.ambiguous_inlier_ratio * evidence.inliers) continue;
    const double apart = Distance(
        state.graph().nodes[static_cast<size_t>(other.candidate.value())].T_world_node, chosen);
    if (apart > options.ambiguous_alternative_m) {
      return absl::StrFormat("node %d (%d inliers) looks as good %.2f m away",
                             other.candidate.value(), other.inliers, apart);
    }
  }
  return std::nullopt;
}

absl::Status ValidateStep(const MapState& state, const PreparedKeyframe& keyframe,
                          const EngineOptions& options, PendingValidation pending,
                          ComputedEdit& computed) {
  KeyframeEdit& edit = computed.edit;
  const int attempt = pending.attempt + 1;
  const EngineOptions relaxed = LookEverywhere(options);
  absl::StatusOr<std::optional<ClosureChoice>> choice =
      FindClosure(state, keyframe, computed.signature, relaxed, edit, computed.belief);
  if (!choice.ok()) return choice.status();
  const CandidateAudit* best = nullptr;
  const CandidateAudit* weak = nullptr;  // The strongest match too weak to judge.
  // A laser keyframe's matches are ICP registrations, each accepted by its
  // own tests; the inlier band is the image verifier's.
  const bool laser = keyframe.scan_points.has_value() && keyframe.image.empty();
  const int min_inliers = laser ? 0 : options.validation.ValidatingMinInliers();
  for (const CandidateAudit& audit : edit.audit) {
    if (audit.stage != AuditStage::kSelection || audit.outcome == AuditOutcome::kRejected) continue;
    const CandidateAudit*& slot = audit.inliers >= min_inliers ? best : weak;
    if (slot == nullptr || audit.inliers > slot->inliers) slot = &audit;
  }
  // Where the closure, if true, says the robot is: near node k (paper §5.2:
  // within 1.25 n x of it, the robot having moved about n x since) or near
  // its own estimate, corrected by the closure and carried on by odometry.
  // The second admits a match with another pass through the same place
  // (nodes of a much-revisited spot lie metres from k but centimetres from
  // the robot); a false closure fails both, its match being at the true place.
  const double radius =
      options.validation.radius_per_attempt * attempt * options.planner.node_spacing_m;
  const Pose2& expected = edit.node.T_world_node;
  if (best != nullptr) {
    const NodeId match = best->candidate;
    const Pose2& at = state.graph().nodes[static_cast<size_t>(match.value())].T_world_node;
    const Pose2& k = state.graph().nodes[static_cast<size_t>(pending.matched.value())].T_world_node;
    const double from_k = Distance(at, k);
    const double from_expected = Distance(at, expected);
    // Where the robot would be had the closure not been made.
    const double from_absent = Distance(at, Compose(pending.undo_correction, expected));
    const double expected_radius = options.validation.expected_radius_m;
    const std::string distances = absl::StrFormat(
        "%.2f m from node %d (<= %.2f m validates), %.2f m from where closure %d puts the robot "
        "(<= %.2f m validates), %.2f m from where odometry alone does",
        from_k, pending.matched.value(), radius, from_expected, pending.closure.value(),
        expected_radius, from_absent);
    const bool near_k = options.validation.validate_near_matched_node && from_k <= radius;
    const double margin = options.validation.absence_margin_m;
    const bool favours_absence = margin >= 0 && from_absent + margin < from_expected;
    if ((!near_k && from_expected > expected_radius) || favours_absence) {
      computed.invalidation = Invalidation{
          pending.closure,
          absl::StrFormat("attempt %d: node %d matched node %d (%d inliers), %s%s", attempt,
                          edit.node.id.value(), match.value(), best->inliers, distances,
                          favours_absence ? ": the match favours the closure's absence" : "")};
      return absl::OkStatus();
    }
    std::string reason =
        absl::StrFormat("validated at attempt %d: node %d matched node %d (%d inliers), %s",
                        attempt, edit.node.id.value(), match.value(), best->inliers, distances);
    // Validated, a position-only closure gets its metric pose as a new loop
    // edge (closure_reregistration.h).
    if (const ClosureRecord* record = state.closure(pending.closure); record != nullptr) {
      std::string why_not;
      if (std::optional<Reregistration> metric =
              ReregisterValidatedClosure(state, *record, options, why_not)) {
        edit.validation_edges.push_back(metric->edge);
        reason += "; " + metric->detail;
      } else if (!why_not.empty()) {
        reason += "; stays position-only: " + why_not;
      }
    }
    edit.closure_changes.push_back({pending.closure, ClosureState::kAccepted, "validator", reason});
    edit.version.cause += absl::StrFormat(": closure %d %s", pending.closure.value(), reason);
    computed.validation.reset();
    if (*choice && (*choice)->accepted.matched == match) {
      // The validating match validates itself too (paper §5.2); its solve
      // takes the validation edge along.
      (*choice)->reason = absl::StrFormat("validates closure %d; needs no validation of its own",
                                          pending.closure.value());
      if (absl::Status s = CommitClosure(state, **choice, ClosureState::kAccepted, options, edit);
          !s.ok()) {
        return s;
      }
      if (edit.loop_edge || edit.validation_edges.empty()) return absl::OkStatus();
      // Its own closure was quarantined: the validation edge is solved alone.
    }
    if (edit.validation_edges.empty()) return absl::OkStatus();
    absl::StatusOr<GraphCorrection> correction = CorrectGraph(state, edit, options);
    if (!correction.ok()) return correction.status();
    edit.pose_updates = std::move(correction->updates);
    edit.version.cause +=
        absl::StrFormat(", corrected by %s in %d iterations, max correction %.2f m",
                        correction->backend, correction->iterations, correction->max_correction_m);
    return absl::OkStatus();
  }
  if (attempt >= options.validation.max_attempts) {
    computed.invalidation = Invalidation{
        pending.closure,
        absl::StrFormat("no match of >= %d inliers in %d attempts%s", min_inliers,
                        options.validation.max_attempts,
                        weak == nullptr ? ""
                                        : absl::StrFormat(" (the last attempt's best: node %d, %d "
                                                          "inliers)",
                                                          weak->candidate.value(), weak->inliers))};
    return absl::OkStatus();
  }
  pending.attempt = attempt;
  computed.validation = pending;
  return absl::OkStatus();
}

}  // namespace loopmap::engine_internal
