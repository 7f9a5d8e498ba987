#include "core/engine/keyframe_processor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/appearance/haar_signature.h"
#include "core/detection/bow_detector.h"
#include "core/detection/laser_detector.h"
#include "core/detection/proposed_loop_gate.h"
#include "core/detection/rank_based_detector.h"
#include "core/engine/active_validation.h"
#include "core/engine/canonical_panorama.h"
#include "core/engine/closure_choice.h"
#include "core/engine/graph_correction.h"
#include "core/engine/scan_codec.h"
#include "core/engine/scan_odometry.h"
#include "core/graph/optimizer/edge_information.h"
#include "core/graph/variance_model.h"
#include "core/verification/feature_codec.h"

namespace loopmap {
namespace {

// A robot's stated sigmas are floored here (1 mm, 1 mrad): a stated zero is
// "very sure", and the optimiser's information stays within 1e6.
constexpr double kMinStatedSigma = 0.001;

struct NodePlacement {
  Pose2 T_world_node;
  double variance = 0.0;
  std::optional<GraphEdge> odometry_edge;
};

absl::StatusOr<NodePlacement> PlaceNode(const MapState& state, const PreparedKeyframe& keyframe,
                                        NodeId id, const EngineOptions& options) {
  const KeyframeInput& input = keyframe.input;
  NodePlacement placement;
  const RobotTrack* track = state.robot(input.robot_id);
  if (track == nullptr) return placement;  // First node of this robot: origin, variance 0.
  if (input.seq <= track->last_seq) {
    return absl::InvalidArgumentError(
        absl::StrFormat("keyframe %d of robot \"%s\": seq is out of order (last acked %d)",
                        input.seq, input.robot_id, track->last_seq));
  }
  const Pose2 T_prev_robot = Between(track->last_T_odom_robot, input.T_odom_robot);
  const double step = std::hypot(T_prev_robot.x, T_prev_robot.y);
  if (step > options.max_step_m) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "keyframe %d of robot \"%s\": odometry jumps %.1f m since the previous keyframe "
        "(limit %.1f m)",
        input.seq, input.robot_id, step, options.max_step_m));
  }
  const GraphNode& previous = state.graph().nodes[static_cast<size_t>(track->last_node.value())];
  placement.T_world_node = Compose(previous.T_world_node, T_prev_robot);
  placement.variance = NextNodeVariance(previous.variance, step, options.variance);
  GraphEdge edge;
  edge.from = track->last_node;
  edge.to = id;
  edge.kind = EdgeKind::kOdometry;
  edge.T_from_to = T_prev_robot;
  edge.variance = OdometryEdgeVariance(step, options.variance);
  // Heading drifts with distance too; the same growth rate in radians per
  // metre is the simplest statement of that, floored for pure rotations.
  edge.theta_sigma = std::max(0.01, options.variance.growth_per_metre * step);
  if (input.odometry_covariance.size() == 9) {
    // The robot's own covariance replaces the model. Its sigmas, read per
    // axis (the larger of x and y) as a loop's are, summarise it for
    // relaxation and path variances (reading it as a radius, sqrt(var_x +
    // var_y), had halved the information when they were all the optimiser
    // saw). Imported (bench/server_backend_bench, Ceres), the chi2 of the
    // file's own edges at the map's poses comes nearer the file's optimum
    // from radius to per axis, and reaches it with the whole information, on
    // intel and on M3500 with every loop kept (additional_loops): the
    // bench's chi2_file_edges against file_optimum_chi2.
    // And the optimiser reads all of it, correlations too: intel imported
    // with its sigmas only ends above its optimum (edge_information.h).
    std::array<double, 9> covariance;
    std::copy(input.odometry_covariance.begin(), input.odometry_covariance.end(),
              covariance.begin());
    SetEdgeCovariance(covariance, kMinStatedSigma, edge);
  }
  // A laser keyframe's edge is the odometry fused with the registration of
  // its scan against the previous node's (scan_odometry.h).
  const LaserPoints* previous_scan = state.scan_points(track->last_node);
  if (options.scan_odometry.enabled && previous_scan != nullptr && keyframe.scan_points) {
    FuseScanIntoEdge(*previous_scan, *keyframe.scan_points, options.scan_odometry, kMinStatedSigma,
                     edge);
  }
  placement.T_world_node = Compose(previous.T_world_node, edge.T_from_to);
  placement.odometry_edge = edge;
  return placement;
}

// The new node's estimate once the edit is applied: the correction's, if it
// moved the node from where the closure placed it.
Pose2 NewNodePoseAfter(const KeyframeEdit& edit) {
  for (const PoseUpdate& update : edit.pose_updates) {
    if (update.node == edit.node.id) return update.T_world_node;
  }
  return edit.node.T_world_node;
}

bool IsCameraKeyframe(const PreparedKeyframe& keyframe) {
  return !keyframe.image.empty() && !keyframe.input.panoramic && keyframe.features.has_value();
}

// The node, its version and its odometry edge, before any closure.
ComputedEdit NewNodeEdit(const MapState& state, const KeyframeInput& input, NodeId id,
                         const NodePlacement& placement, int64_t now_micros) {
  ComputedEdit computed;
  KeyframeEdit& edit = computed.edit;
  edit.version.id = state.next_version();
  edit.version.parent = state.head();
  edit.version.created_micros = now_micros;
  edit.version.cause = absl::StrFormat("keyframe %d of robot \"%s\"", input.seq, input.robot_id);
  edit.node.id = id;
  edit.node.robot_id = input.robot_id;
  edit.node.seq = input.seq;
  edit.node.stamp = input.stamp;
  edit.node.T_odom_robot = input.T_odom_robot;
  edit.node.T_world_node = placement.T_world_node;
  edit.node.variance = placement.variance;
  edit.node.created_version = edit.version.id;
  edit.odometry_edge = placement.odometry_edge;
  return computed;
}

// Computes the Haar signature (it depends on the estimated heading) and lists
// every descriptor to persist with the node.
absl::Status AddDescriptors(const PreparedKeyframe& keyframe, const EngineOptions& options,
                            ComputedEdit& computed) {
  const KeyframeInput& input = keyframe.input;
  KeyframeEdit& edit = computed.edit;
  const NodeId id = edit.node.id;
  if (!keyframe.image.empty()) {
    // Panoramas are signed as seen at world heading 0, by the estimate.
    absl::StatusOr<HaarSignature> signature = ComputeHaarSignature(
        input.panoramic ? RollPanoramaToWorld(keyframe.image, edit.node.T_world_node.theta)
                        : keyframe.image,
        options.haar);
    if (!signature.ok()) {
      return absl::InvalidArgumentError(absl::StrFormat("keyframe %d of robot \"%s\": image: %s",
                                                        input.seq, input.robot_id,
                                                        signature.status().message()));
    }
    computed.signature = *std::move(signature);
    edit.descriptors.push_back(
        {id, DescriptorRecordKind::kHaar, EncodeHaarSignature(*computed.signature)});
  }
  if (keyframe.features) {
    edit.descriptors.push_back(
        {id, DescriptorRecordKind::kOrb, EncodeFeatures(*keyframe.features)});
  }
  if (IsCameraKeyframe(keyframe)) {
    edit.descriptors.push_back(
        {id, DescriptorRecordKind::kBow, ""});  // Marker: this node is in the BoW index.
  }
  if (!input.raw_descriptor.empty()) {
    edit.descriptors.push_back({id, DescriptorRecordKind::kRaw, input.raw_descriptor});
  }
  if (input.panoramic && !input.depth.empty()) {
    edit.descriptors.push_back({id, DescriptorRecordKind::kDepth, EncodeDepth(input.depth)});
  }
  if (!input.scan_ranges.empty()) {
    edit.descriptors.push_back(
        {id, DescriptorRecordKind::kScan,
         EncodeScan({input.scan_angle_min, input.scan_angle_increment, input.scan_ranges})});
  }
  return absl::OkStatus();
}

double TranslationSigma(const ClosureEvidence& evidence) {
  return std::sqrt(std::max(evidence.covariance[0], evidence.covariance[4]));
}

// The probabilistic framework (§5.1): the robot's Bayes filter, stepped with
// this keyframe's retrieval, names at most one candidate; `belief` receives
// the stepped filter. Scores are made "higher = more similar, 0 = no
// evidence" as the filter expects: BoW scores as they are, Haar scores by how
// far they fall below T_S.
std::optional<NodeId> BayesCandidate(const MapState& state, const PreparedKeyframe& keyframe,
                                     const std::optional<HaarSignature>& signature,
                                     const EngineOptions& options,
                                     absl::FunctionRef<bool(NodeId)> eligible, KeyframeEdit& edit,
                                     std::optional<BayesLoopFilter>& belief) {
  const KeyframeInput& input = keyframe.input;
  const NodeId id = edit.node.id;
  const RobotTrack* track = state.robot(input.robot_id);
  BayesLoopFilter filter = track != nullptr ? track->belief : BayesLoopFilter(options.bayes);
  std::vector<ScoredNode> scored;
  const size_t k = static_cast<size_t>(options.bayes_retrieved);
  if (IsCameraKeyframe(keyframe)) {
    absl::StatusOr<std::vector<BowWordId>> words =
        state.vocabulary().Quantize(keyframe.features->descriptors);
    if (words.ok()) {
      for (const BowIndex::ScoredNode& s :
           state.bow_index().Query(MakeBowBag(*words), k, eligible)) {
        scored.push_back({s.id, s.score});
      }
    }
  } else if (signature) {
    for (const HaarIndex::ScoredNode& s : state.haar().Query(*signature, k, eligible)) {
      const double below = options.detection.max_appearance_score - s.score;
      if (below > 0) scored.push_back({s.id, below});
    }
  }
  auto neighbours = [&](NodeId node) {
    std::vector<NodeId> out;
    for (NodeId n : {state.previous_of(node), state.next_of(node)}) {
      if (n.valid() && n.value() < id.value()) out.push_back(n);
    }
    return out;
  };
  filter.Step(scored, static_cast<int64_t>(state.node_count()), neighbours);
  const std::optional<LoopHypothesis> best = filter.Best();
  const std::optional<LoopHypothesis> proposal = filter.Proposal();
  belief = filter;
  if (best) {
    CandidateAudit audit;
    audit.query = id;
    audit.candidate = best->node;
    audit.stage = AuditStage::kBayes;
    audit.outcome = proposal ? AuditOutcome::kProposed : AuditOutcome::kRejected;
    audit.reason =
        absl::StrFormat("posterior %.3f, with its neighbours %.3f %s %.2f (new place %.3f)",
                        best->posterior, best->neighbourhood,
                        proposal ? ">" : "<=", options.bayes.accept_posterior, filter.new_place());
    audit.thresholds = {{"accept_posterior", options.bayes.accept_posterior}};
    edit.audit.push_back(std::move(audit));
  }
  if (!proposal) return std::nullopt;
  return proposal->node;
}

}  // namespace

namespace engine_internal {

absl::StatusOr<std::optional<ClosureChoice>> FindClosure(
    const MapState& state, const PreparedKeyframe& keyframe,
    const std::optional<HaarSignature>& signature, const EngineOptions& options, KeyframeEdit& edit,
    std::optional<BayesLoopFilter>& belief) {
  const KeyframeInput& input = keyframe.input;
  const NodeId id = edit.node.id;
  std::optional<ClosureChoice> choice;
  auto take = [&](Detection& detection, ClosureDetector detector, std::string reason,
                  double loop_variance) {
    for (CandidateAudit& audit : detection.audit) edit.audit.push_back(std::move(audit));
    if (detection.accepted && !choice) {
      choice = ClosureChoice{.accepted = *detection.accepted,
                             .detector = detector,
                             .reason = std::move(reason),
                             .loop_variance = loop_variance,
                             .loop_information = std::nullopt,
                             .additional = {}};
    }
  };
  // Recent nodes of the same robot are linked by odometry: excluded by the
  // distance travelled since them, not by a count.
  const RobotTrack* track = state.robot(input.robot_id);
  const double travelled_now = track == nullptr ? 0.0
                                                : state.travelled(track->last_node) +
                                                      std::hypot(edit.odometry_edge->T_from_to.x,
                                                                 edit.odometry_edge->T_from_to.y);
  auto eligible = [&](NodeId candidate) {
    // After a restoration the scan and BoW indexes still hold the nodes being
    // replayed; a keyframe never matches itself or a later node.
    if (candidate.value() >= id.value()) return false;
    if (input.position_prior) {
      // Context gating: only places consistent with the absolute position.
      const GraphNode& node = state.graph().nodes[static_cast<size_t>(candidate.value())];
      const double reach =
          options.position_prior_sigmas * input.position_prior->sigma_m + node.variance;
      if (std::hypot(node.T_world_node.x - input.position_prior->x,
                     node.T_world_node.y - input.position_prior->y) > reach) {
        return false;
      }
    }
    const NodeRecord& record = state.node(candidate);
    if (record.robot_id != input.robot_id) return true;
    return travelled_now - state.travelled(candidate) >= options.detection.recent_exclusion_m;
  };
  auto features = [&](NodeId candidate) { return state.features(candidate); };
  // With the probabilistic framework the images' candidates are the one node
  // the filter believes in (or none); the same validations follow.
  const bool bayes = options.framework == LoopFramework::kBayes &&
                     (IsCameraKeyframe(keyframe) || signature.has_value());
  const std::optional<NodeId> believed =
      bayes ? BayesCandidate(state, keyframe, signature, options, eligible, edit, belief)
            : std::nullopt;
  auto image_eligible = [&](NodeId candidate) {
    return (!bayes || (believed && candidate == *believed)) && eligible(candidate);
  };

  DetectionQuery query{id,      edit.node.T_world_node, edit.node.variance, nullptr,
                       nullptr, input.panoramic};
  if (IsCameraKeyframe(keyframe)) {
    absl::StatusOr<std::vector<BowWordId>> words =
        state.vocabulary().Quantize(keyframe.features->descriptors);
    if (words.ok()) {
      const BowBag bag = MakeBowBag(*words);
      Detection detection =
          DetectBow({id, edit.node.T_world_node, edit.node.variance, &bag, &*keyframe.features},
                    {state.bow_index(), state.graph(), features, image_eligible}, options.camera);
      take(detection, ClosureDetector::kBow, "perspective verification accepted",
           options.camera.closure_position_sigma_m);
    }
  } else if (signature) {
    query.signature = &*signature;
    query.features = keyframe.features ? &*keyframe.features : nullptr;
    query.depth = &input.depth;
    auto depth = [&](NodeId candidate) { return state.depth(candidate); };
    Detection detection =
        DetectRankBased(query, {state.haar(), state.graph(), features, image_eligible, depth},
                        options.detection, options.verifier);
    const std::string reason =
        detection.accepted
            ? absl::StrFormat("%d inliers >= %d, %.2f m < T_D %.2f m",
                              detection.accepted->evidence.inliers, options.detection.min_inliers,
                              detection.accepted->evidence.distance_m,
                              options.detection.max_selection_distance_m)
            : "";
    // The evidence's own sigma: the registration's for a metric closure,
    // closure_position_sigma_m for a position-only one.
    const double sigma = detection.accepted ? TranslationSigma(detection.accepted->evidence) : 0;
    take(detection, ClosureDetector::kRankBased, reason, sigma);
  }
  if (!choice && keyframe.scan_context && keyframe.scan_points) {
    auto points = [&](NodeId candidate) { return state.scan_points(candidate); };
    Detection detection =
        DetectLaser({id, edit.node.T_world_node, edit.node.variance, &*keyframe.scan_context,
                     &*keyframe.scan_points},
                    {state.scan_index(), state.graph(), points, eligible}, options.laser);
    const double sigma = detection.accepted ? TranslationSigma(detection.accepted->evidence) : 0;
    take(detection, ClosureDetector::kLaser, "ICP registration accepted", sigma);
  }
  if (input.proposed_loops.empty()) return choice;

  auto node_at_stamp = [&](double stamp) {
    return state.NodeAtStamp(stamp, options.proposed_loops.stamp_tolerance_s);
  };
  absl::StatusOr<ProposedLoopDecision> decision = GateProposedLoops(
      query, input.proposed_loops, state.graph(), node_at_stamp, options.proposed_loops);
  if (!decision.ok()) {
    return absl::Status(decision.status().code(),
                        absl::StrFormat("keyframe %d of robot \"%s\": %s", input.seq,
                                        input.robot_id, decision.status().message()));
  }
  for (CandidateAudit& audit : decision->audit) {
    if (choice && audit.outcome != AuditOutcome::kRejected) {
      audit.outcome = AuditOutcome::kNotSelected;
      audit.reason += "; the map's own detector closed this keyframe";
    }
    edit.audit.push_back(std::move(audit));
  }
  if (!choice && !decision->accepted.empty()) {
    auto proposed = [](const ProposedLoopDecision::Accepted& accepted) {
      return ClosureChoice{.accepted = accepted.candidate,
                           .detector = ClosureDetector::kProposed,
                           .reason = "robot proposal consistent with the map's estimate",
                           .loop_variance = TranslationSigma(accepted.candidate.evidence),
                           // The robot stated the loop's covariance: the optimiser reads it whole.
                           .loop_information = InformationFromCovariance(
                               accepted.candidate.evidence.covariance, kMinStatedSigma),
                           .additional = {}};
    };
    choice = proposed(decision->accepted.front());
    for (size_t k = 1; k < decision->accepted.size(); ++k) {
      choice->additional.push_back(proposed(decision->accepted[k]));
    }
  }
  return choice;
}

namespace {

// The closure record of `choice` with id `id` and its loop edge; the audit
// record that accepted it is tied to it (and marked pending if it is).
AdditionalLoop RecordClosure(const ClosureChoice& choice, ClosureId id, ClosureState state,
                             KeyframeEdit& edit) {
  const AcceptedCandidate& accepted = choice.accepted;
  AdditionalLoop loop;
  ClosureRecord& closure = loop.closure;
  closure.id = id;
  closure.query = edit.node.id;
  closure.matched = accepted.matched;
  closure.state = state;
  closure.evidence = accepted.evidence;
  closure.created_version = edit.version.id;
  closure.detector = choice.detector;
  closure.reason = choice.reason;
  for (CandidateAudit& audit : edit.audit) {
    if (audit.candidate == accepted.matched && audit.outcome == AuditOutcome::kAccepted) {
      audit.closure = closure.id;
      if (state == ClosureState::kPending) audit.outcome = AuditOutcome::kPending;
    }
  }
  GraphEdge& edge = loop.edge;
  edge.from = accepted.matched;
  edge.to = edit.node.id;
  edge.kind = EdgeKind::kLoop;
  edge.T_from_to = accepted.evidence.T_matched_query;
  edge.variance = choice.loop_variance;
  edge.theta_sigma = accepted.heading_sigma_rad;
  edge.information = choice.loop_information;
  return loop;
}

// Robots' frames are not merged on closures yet (issue 13): each robot's
// first node is its own origin, so a gate that compared positions across two
// robots compared numbers that nothing relates. A closure into another
// robot's node is therefore kept as a candidate with the reason (for the
// audit, and for the merge that will weigh such closures), and the graph
// does not take it.
std::string InterFrameReason(const MapState& state, NodeId matched, const std::string& robot) {
  const std::string& other = state.node(matched).robot_id;
  if (other == robot) return "";
  return absl::StrFormat(
      "held as a candidate: node %d is in robot \"%s\"'s frame, not robot \"%s\"'s, and "
      "frames are not merged on closures (no gate can compare positions across them)",
      matched.value(), other, robot);
}

void HoldInterFrameClosure(const MapState& state, const ClosureChoice& choice,
                           const std::string& why, KeyframeEdit& edit) {
  AdditionalLoop held =
      RecordClosure(choice, state.next_closure_id(), ClosureState::kCandidate, edit);
  held.closure.reason = choice.reason + "; " + why;
  edit.closure = std::move(held.closure);
  for (CandidateAudit& audit : edit.audit) {
    if (audit.outcome != AuditOutcome::kAccepted) continue;
    audit.outcome =
        audit.closure == edit.closure->id ? AuditOutcome::kRejected : AuditOutcome::kNotSelected;
    audit.reason += "; " + why;
  }
  edit.version.cause += ": " + why;
}

}  // namespace

absl::Status CommitClosure(const MapState& state, const ClosureChoice& choice,
                           ClosureState closure_state, const EngineOptions& options,
                           KeyframeEdit& edit) {
  const AcceptedCandidate& accepted = choice.accepted;
  AdditionalLoop main = RecordClosure(choice, state.next_closure_id(), closure_state, edit);
  const ClosureRecord& closure = edit.closure.emplace(std::move(main.closure));
  const GraphEdge& loop = edit.loop_edge.emplace(main.edge);
  for (const ClosureChoice& more : choice.additional) {
    if (const std::string why = InterFrameReason(state, more.accepted.matched, edit.node.robot_id);
        !why.empty()) {
      for (CandidateAudit& audit : edit.audit) {
        if (audit.candidate != more.accepted.matched || audit.outcome != AuditOutcome::kAccepted)
          continue;
        audit.outcome = AuditOutcome::kNotSelected;
        audit.reason += "; " + why;
      }
      continue;
    }
    if (closure_state != ClosureState::kAccepted) {
      // Restoring a pending closure replays its keyframe with no closure at
      // all, so only an accepted closure brings others along.
      for (CandidateAudit& audit : edit.audit) {
        if (audit.candidate != more.accepted.matched || audit.outcome != AuditOutcome::kAccepted)
          continue;
        audit.outcome = AuditOutcome::kNotSelected;
        audit.reason += "; the keyframe's closure is pending validation";
      }
      continue;
    }
    const ClosureId id(closure.id.value() + 1 + static_cast<int64_t>(edit.additional_loops.size()));
    edit.additional_loops.push_back(RecordClosure(more, id, closure_state, edit));
  }

  const GraphNode& matched = state.graph().nodes[static_cast<size_t>(accepted.matched.value())];
  const Pose2 odometry_estimate = edit.node.T_world_node;
  edit.node.T_world_node = Compose(matched.T_world_node, loop.T_from_to);
  absl::StatusOr<GraphCorrection> correction = CorrectGraph(state, edit, options);
  if (!correction.ok()) return correction.status();
  const double max_chi2 = options.quarantine.max_loop_chi2;
  const auto worst = std::max_element(correction->loop_chi2.begin(), correction->loop_chi2.end());
  if (max_chi2 > 0 && worst != correction->loop_chi2.end() && *worst > max_chi2) {
    // The graph cannot agree with it: quarantined before it is published,
    // and with it the loops closed alongside (they were solved together).
    const size_t which = static_cast<size_t>(worst - correction->loop_chi2.begin());
    const std::string why = absl::StrFormat(
        "quarantined after the solve: loop residual chi2 %.2f > %.2f%s (%s), max correction %.2f m",
        *worst, max_chi2,
        which == 0 ? ""
                   : absl::StrFormat(" on the loop to node %d closed alongside",
                                     edit.additional_loops[which - 1].edge.from.value()),
        correction->backend, correction->max_correction_m);
    for (CandidateAudit& audit : edit.audit) {
      if (!audit.closure) continue;
      const bool additional = *audit.closure != closure.id;
      if (additional && audit.closure->value() <= closure.id.value()) continue;
      audit.stage = AuditStage::kBackend;
      audit.outcome = AuditOutcome::kRejected;
      audit.reason = why;
      if (additional) audit.closure.reset();  // Its record is not kept.
    }
    edit.closure->state = ClosureState::kRejected;
    edit.closure->reason = why;
    edit.loop_edge.reset();
    edit.additional_loops.clear();
    DiscardCorrection(state, options);
    edit.node.T_world_node = odometry_estimate;
    edit.version.cause += ": " + why;
    return absl::OkStatus();
  }
  edit.pose_updates = std::move(correction->updates);
  edit.version.cause += absl::StrFormat(
      ": closure %d %s (node %d ~ node %d)%s, corrected by %s in %d iterations, max "
      "correction %.2f m",
      closure.id.value(), ClosureStateName(closure_state), edit.node.id.value(),
      accepted.matched.value(),
      edit.additional_loops.empty()
          ? ""
          : absl::StrFormat(" and %d more loops", edit.additional_loops.size()),
      correction->backend, correction->iterations, correction->max_correction_m);
  return absl::OkStatus();
}

}  // namespace engine_internal

using engine_internal::ClosureChoice;
using engine_internal::CommitClosure;
using engine_internal::Doubt;
using engine_internal::FindClosure;
using engine_internal::ValidateStep;

NodeDescriptors TakeDescriptors(ComputedEdit& computed, PreparedKeyframe& keyframe) {
  NodeDescriptors descriptors;
  descriptors.bag_of_words = IsCameraKeyframe(keyframe);
  descriptors.signature = std::move(computed.signature);
  descriptors.features = std::move(keyframe.features);
  descriptors.scan_context = std::move(keyframe.scan_context);
  descriptors.scan_points = std::move(keyframe.scan_points);
  if (keyframe.input.panoramic) descriptors.depth = keyframe.input.depth;
  return descriptors;
}

namespace {

// A keyframe that closes nothing (and changes no closure) while the last
// correction is interrupted pays for its next step: its edit carries the
// poses that step moved, so the version it makes publishes them.
absl::Status ResumeCorrection(const MapState& state, const EngineOptions& options,
                              ComputedEdit& computed) {
  KeyframeEdit& edit = computed.edit;
  if (edit.closure || !edit.closure_changes.empty() || !edit.pose_updates.empty() ||
      !engine_internal::CorrectionInterrupted(state, options)) {
    return absl::OkStatus();
  }
  absl::StatusOr<engine_internal::GraphCorrection> correction =
      engine_internal::CorrectGraph(state, edit, options);
  if (!correction.ok()) return correction.status();
  edit.pose_updates = std::move(correction->updates);
  edit.version.cause += absl::StrFormat(": correction resumed by %s, max correction %.3g m",
                                        correction->backend, correction->max_correction_m);
  return absl::OkStatus();
}

absl::StatusOr<ComputedEdit> DecideKeyframe(const MapState& state, const PreparedKeyframe& keyframe,
                                            const EngineOptions& options, int64_t now_micros,
                                            const InputDirective& directive) {
  const std::optional<std::string>& force_no_closure = directive.no_closure;
  const KeyframeInput& input = keyframe.input;
  const NodeId id = state.next_node_id();
  absl::StatusOr<NodePlacement> placement = PlaceNode(state, keyframe, id, options);
  if (!placement.ok()) return placement.status();
  ComputedEdit computed = NewNodeEdit(state, input, id, *placement, now_micros);
  if (absl::Status status = AddDescriptors(keyframe, options, computed); !status.ok()) {
    return status;
  }
  const RobotTrack* track = state.robot(input.robot_id);
  if (track != nullptr && track->planner.validation && !force_no_closure) {
    if (absl::Status status =
            ValidateStep(state, keyframe, options, *track->planner.validation, computed);
        !status.ok()) {
      return status;
    }
    return computed;
  }
  absl::StatusOr<std::optional<ClosureChoice>> choice =
      FindClosure(state, keyframe, computed.signature, options, computed.edit, computed.belief);
  if (!choice.ok()) return choice.status();
  if (!*choice) return computed;
  if (force_no_closure) {
    for (CandidateAudit& audit : computed.edit.audit) {
      if (audit.outcome != AuditOutcome::kAccepted) continue;
      audit.outcome = AuditOutcome::kRejected;
      audit.reason = *force_no_closure;
    }
    computed.edit.version.cause += ": forced to no loop closure (" + *force_no_closure + ")";
    return computed;
  }
  if (const std::string why =
          engine_internal::InterFrameReason(state, (*choice)->accepted.matched, input.robot_id);
      !why.empty()) {
    engine_internal::HoldInterFrameClosure(state, **choice, why, computed.edit);
    return computed;
  }
  const std::optional<std::string> doubt = Doubt(
      state, **choice, computed.edit.audit, computed.edit.node.T_world_node, options.validation);
  const bool uncertain = doubt.has_value();
  if (uncertain) (*choice)->reason += "; pending validation: " + *doubt;
  const Pose2 before_commit = computed.edit.node.T_world_node;
  if (absl::Status status = CommitClosure(
          state, **choice, uncertain ? ClosureState::kPending : ClosureState::kAccepted, options,
          computed.edit);
      !status.ok()) {
    return status;
  }
  const bool pending = uncertain && computed.edit.closure->state == ClosureState::kPending;
  if (pending && directive.approved && directive.approved->matched == (*choice)->accepted.matched) {
    // Approved by an operator before this replay: pending, then accepted in
    // the same edit, so the closure's transitions still name the approver.
    computed.edit.closure_changes.push_back(
        {computed.edit.closure->id, ClosureState::kAccepted, directive.approved->actor,
         "approved: " + directive.approved->reason + " (the approval holds in this replay)"});
    return computed;
  }
  if (pending) {
    // The restoration point is the state before this edit (paper §5.3).
    PendingValidation validation;
    validation.closure = computed.edit.closure->id;
    validation.matched = (*choice)->accepted.matched;
    validation.restore_to = state.head();
    validation.pre_commit_edges = state.graph().edges.size();
    validation.max_attempts = options.validation.max_attempts;
    validation.undo_correction = Compose(before_commit, Inverse(NewNodePoseAfter(computed.edit)));
    computed.validation = std::move(validation);
  }
  return computed;
}

}  // namespace

absl::StatusOr<ComputedEdit> ComputeKeyframeEdit(const MapState& state,
                                                 const PreparedKeyframe& keyframe,
                                                 const EngineOptions& options, int64_t now_micros,
                                                 const InputDirective& directive) {
  absl::StatusOr<ComputedEdit> computed =
      DecideKeyframe(state, keyframe, options, now_micros, directive);
  if (!computed.ok()) return computed;
  if (absl::Status status = ResumeCorrection(state, options, *computed); !status.ok()) {
    return status;
  }
  return computed;
}

}  // namespace loopmap
