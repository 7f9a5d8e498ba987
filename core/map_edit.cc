#include "core/map_edit.h"

#include "absl/strings/str_cat.h"

namespace loopmap {

const char* DescriptorRecordKindName(DescriptorRecordKind kind) {
  switch (kind) {
    case DescriptorRecordKind::kHaar:
      return "haar";
    case DescriptorRecordKind::kOrb:
      return "orb";
    case DescriptorRecordKind::kRaw:
      return "raw";
    case DescriptorRecordKind::kBow:
      return "bow";
    case DescriptorRecordKind::kDepth:
      return "depth";
    case DescriptorRecordKind::kScan:
      return "scan";
  }
  return "unknown";
}

const char* PoseMethodName(PoseMethod method) {
  switch (method) {
    case PoseMethod::kUnknown:
      return "";
    case PoseMethod::kPositionOnly:
      return "position_only";
    case PoseMethod::kPanoramaColumnShift:
      return "position_only+panorama_column_shift";
    case PoseMethod::kPanoramaDepth:
      return "umeyama+panorama_depth";
    case PoseMethod::kBowPerspective:
      return "position_only+bow+perspective";
    case PoseMethod::kScanIcp:
      return "scan_context+plicp";
    case PoseMethod::kProposed:
      return "proposed";
  }
  return "unknown";
}

std::string PoseMethodText(const ClosureEvidence& evidence) {
  switch (evidence.method) {
    case PoseMethod::kPanoramaDepth:
      return absl::StrCat(PoseMethodName(evidence.method), ": ", evidence.method_detail);
    case PoseMethod::kProposed:
      return absl::StrCat(PoseMethodName(evidence.method), ":", evidence.method_detail);
    case PoseMethod::kUnknown:
      return evidence.method_detail;
    default:
      return PoseMethodName(evidence.method);
  }
}

const char* ClosureDetectorName(ClosureDetector detector) {
  switch (detector) {
    case ClosureDetector::kRankBased:
      return "rank_based/haar+orb";
    case ClosureDetector::kBow:
      return "bow+perspective";
    case ClosureDetector::kLaser:
      return "scan_context+plicp";
    case ClosureDetector::kProposed:
      return "proposed";
  }
  return "unknown";
}

std::string ClosureDetectorText(const ClosureRecord& closure) {
  if (closure.detector == ClosureDetector::kProposed) {
    return absl::StrCat(ClosureDetectorName(closure.detector), "/", closure.evidence.method_detail);
  }
  return ClosureDetectorName(closure.detector);
}

const char* AuditStageName(AuditStage stage) {
  switch (stage) {
    case AuditStage::kRetrieval:
      return "retrieval";
    case AuditStage::kGate:
      return "gate";
    case AuditStage::kVerification:
      return "verification";
    case AuditStage::kSelection:
      return "selection";
    case AuditStage::kBayes:
      return "bayes";
    case AuditStage::kBackend:
      return "backend";
    case AuditStage::kProposedGate:
      return "proposed_gate";
  }
  return "unknown";
}

const char* AuditOutcomeName(AuditOutcome outcome) {
  switch (outcome) {
    case AuditOutcome::kRejected:
      return "rejected";
    case AuditOutcome::kAccepted:
      return "accepted";
    case AuditOutcome::kPending:
      return "pending";
    case AuditOutcome::kNotSelected:
      return "not_selected";
    case AuditOutcome::kProposed:
      return "proposed";
  }
  return "unknown";
}

const char* ClosureStateName(ClosureState state) {
  switch (state) {
    case ClosureState::kCandidate:
      return "candidate";
    case ClosureState::kRejected:
      return "rejected";
    case ClosureState::kPending:
      return "pending";
    case ClosureState::kAccepted:
      return "accepted";
    case ClosureState::kRevoked:
      return "revoked";
  }
  return "unknown";
}

std::vector<const GraphEdge*> EdgesOf(const KeyframeEdit& edit) {
  std::vector<const GraphEdge*> edges;
  if (edit.odometry_edge) edges.push_back(&*edit.odometry_edge);
  for (const GraphEdge& edge : edit.validation_edges) edges.push_back(&edge);
  if (edit.loop_edge) edges.push_back(&*edit.loop_edge);
  for (const AdditionalLoop& loop : edit.additional_loops) edges.push_back(&loop.edge);
  return edges;
}

std::vector<const ClosureRecord*> ClosuresOf(const KeyframeEdit& edit) {
  std::vector<const ClosureRecord*> closures;
  if (edit.closure) closures.push_back(&*edit.closure);
  for (const AdditionalLoop& loop : edit.additional_loops) closures.push_back(&loop.closure);
  return closures;
}

}  // namespace loopmap
