#include "server/proto_convert.h"

#include "storage/audit_thresholds_json.h"

namespace loopmap {

KeyframeInput FromProto(const v1::Keyframe& keyframe) {
  KeyframeInput input;
  input.map = keyframe.map();
  input.robot_id = keyframe.robot_id();
  input.seq = keyframe.seq();
  input.stamp = keyframe.stamp();
  input.T_odom_robot = {keyframe.odometry().x(), keyframe.odometry().y(),
                        keyframe.odometry().theta()};
  input.odometry_covariance.assign(keyframe.odometry_covariance().begin(),
                                   keyframe.odometry_covariance().end());
  input.image = keyframe.image();
  input.panoramic = keyframe.panoramic();
  input.depth.assign(keyframe.depth().begin(), keyframe.depth().end());
  if (keyframe.has_scan()) {
    input.scan_angle_min = keyframe.scan().angle_min();
    input.scan_angle_increment = keyframe.scan().angle_increment();
    input.scan_ranges.assign(keyframe.scan().ranges().begin(), keyframe.scan().ranges().end());
  }
  input.frontier_headings.assign(keyframe.frontier_headings().begin(),
                                 keyframe.frontier_headings().end());
  input.raw_descriptor = keyframe.raw_descriptor();
  if (keyframe.has_position_prior()) {
    input.position_prior =
        PositionPrior{keyframe.position_prior().x(), keyframe.position_prior().y(),
                      keyframe.position_prior().sigma_m()};
  }
  for (const v1::ProposedLoop& proposed : keyframe.proposed_loops()) {
    ProposedLoop loop;
    if (proposed.target_case() == v1::ProposedLoop::kMatchedNode) {
      loop.matched_node = proposed.matched_node();
    } else if (proposed.target_case() == v1::ProposedLoop::kMatchedStamp) {
      loop.matched_stamp = proposed.matched_stamp();
    }
    loop.T_matched_query = {proposed.relative_pose().x(), proposed.relative_pose().y(),
                            proposed.relative_pose().theta()};
    // A covariance of the wrong size stays all-zero and is refused as such.
    if (proposed.covariance_size() == 9) {
      for (int k = 0; k < 9; ++k) loop.covariance[k] = proposed.covariance(k);
    }
    loop.score = proposed.score();
    loop.source = proposed.source();
    input.proposed_loops.push_back(std::move(loop));
  }
  return input;
}

v1::Pose2D ToProto(const Pose2& pose) {
  v1::Pose2D out;
  out.set_x(pose.x);
  out.set_y(pose.y);
  out.set_theta(pose.theta);
  return out;
}

v1::GraphNode ToProto(const NodeRecord& node) {
  v1::GraphNode out;
  out.set_id(node.id.value());
  out.set_robot_id(node.robot_id);
  out.set_seq(node.seq);
  out.set_stamp(node.stamp);
  *out.mutable_pose() = ToProto(node.T_world_node);
  out.set_variance(node.variance);
  out.set_created_version(node.created_version.value());
  return out;
}

v1::GraphEdge ToProto(const GraphEdge& edge) {
  v1::GraphEdge out;
  out.set_from(edge.from.value());
  out.set_to(edge.to.value());
  out.set_kind(edge.kind == EdgeKind::kLoop ? v1::EDGE_KIND_LOOP : v1::EDGE_KIND_ODOMETRY);
  *out.mutable_measurement() = ToProto(edge.T_from_to);
  out.set_variance(edge.variance);
  out.set_theta_sigma(edge.theta_sigma);
  if (edge.information) {
    for (double value : *edge.information) out.add_information(value);
  }
  return out;
}

v1::Closure ToProto(const ClosureRecord& closure) {
  v1::Closure out;
  out.set_id(closure.id.value());
  out.set_query_node(closure.query.value());
  out.set_matched_node(closure.matched.value());
  out.set_state(static_cast<v1::ClosureState>(static_cast<int>(closure.state)));
  out.set_appearance_score(closure.evidence.appearance_score);
  out.set_distance_m(closure.evidence.distance_m);
  out.set_matches(closure.evidence.matches);
  out.set_inliers(closure.evidence.inliers);
  *out.mutable_relative_pose() = ToProto(closure.evidence.T_matched_query);
  for (double c : closure.evidence.covariance) out.add_covariance(c);
  out.set_method(PoseMethodText(closure.evidence));
  out.set_detector(ClosureDetectorText(closure));
  out.set_reason(closure.reason);
  out.set_created_version(closure.created_version.value());
  return out;
}

v1::CandidateAuditRecord ToProto(const CandidateAudit& audit) {
  v1::CandidateAuditRecord out;
  out.set_query_node(audit.query.value());
  out.set_candidate_node(audit.candidate.value());
  out.set_stage(AuditStageName(audit.stage));
  out.set_outcome(AuditOutcomeName(audit.outcome));
  out.set_reason(audit.reason);
  out.set_appearance_score(audit.appearance_score);
  out.set_distance_m(audit.distance_m);
  out.set_variance_m(audit.variance_m);
  out.set_matches(audit.matches);
  out.set_inliers(audit.inliers);
  out.set_thresholds(EncodeThresholdsJson(audit.thresholds));
  return out;
}

v1::VersionInfo ToProto(const VersionRecord& version) {
  v1::VersionInfo out;
  out.set_version(version.id.value());
  out.set_parent(version.parent.valid() ? version.parent.value() : 0);
  out.set_cause(version.cause);
  out.set_created_micros(version.created_micros);
  out.set_state(version.abandoned ? "abandoned" : "active");
  out.set_abandoned_reason(version.abandoned_reason);
  return out;
}

v1::NodeMove ToProto(const NodeMove& move) {
  v1::NodeMove out;
  out.set_node(move.node.value());
  *out.mutable_from() = ToProto(move.from);
  *out.mutable_to() = ToProto(move.to);
  out.set_moved_m(move.moved_m);
  out.set_turned_rad(move.turned_rad);
  return out;
}

v1::NavigationTarget ToProto(const PlannerDecision& decision) {
  v1::NavigationTarget out;
  out.set_mode(static_cast<v1::NavigationMode>(static_cast<int>(decision.state.mode)));
  if (decision.target) {
    out.set_has_target(true);
    out.set_target_node(decision.target->value());
    *out.mutable_target_pose() = ToProto(decision.target_pose);
  }
  if (decision.heading) {
    out.set_has_heading(true);
    out.set_heading(*decision.heading);
  }
  out.set_distance_since_closure_m(decision.state.distance_since_closure_m);
  out.set_reason(decision.reason);
  if (const std::optional<PendingValidation>& v = decision.state.validation) {
    out.set_pending_closure(v->closure.value());
    out.set_validation_attempt(v->attempt + 1);
    out.set_restoration_version(v->restore_to.value());
    *out.mutable_undo_correction() = ToProto(v->undo_correction);
    if (v->visit) {
      out.set_has_validation_node(true);
      out.set_validation_node(v->visit->value());
      *out.mutable_validation_pose() = ToProto(decision.visit_pose);
    }
  }
  // The loop-closing target the robot resumes after validation.
  if (decision.state.target) {
    out.set_has_loop_target(true);
    out.set_loop_target_node(decision.state.target->value());
  }
  return out;
}

PlannerState PlannerStateFromProto(const v1::NavigationTarget& navigation) {
  PlannerState state;
  if (navigation.mode() != v1::NAVIGATION_MODE_UNSPECIFIED) {
    state.mode = static_cast<PlannerMode>(static_cast<int>(navigation.mode()));
  }
  state.distance_since_closure_m = navigation.distance_since_closure_m();
  if (navigation.has_loop_target()) {
    state.target = NodeId(navigation.loop_target_node());
  } else if (navigation.has_target() &&
             navigation.mode() ==
                 v1::NAVIGATION_MODE_LOOP_CLOSING) {  // Acks before has_loop_target.
    state.target = NodeId(navigation.target_node());
  }
  if (navigation.pending_closure() > 0) {
    // pre_commit_edges is not on the wire: the session sets it from the
    // restoration point it rebuilds.
    PendingValidation v;
    v.closure = ClosureId(navigation.pending_closure());
    v.matched = NodeId(navigation.target_node());
    v.restore_to = VersionId(navigation.restoration_version());
    v.attempt = navigation.validation_attempt() - 1;
    if (navigation.has_validation_node()) v.visit = NodeId(navigation.validation_node());
    if (navigation.has_undo_correction()) {
      const v1::Pose2D& undo = navigation.undo_correction();
      v.undo_correction = {undo.x(), undo.y(), undo.theta()};
    }
    state.validation = v;
  }
  return state;
}

v1::KeyframeResult ToProto(const KeyframeOutcome& outcome) {
  const KeyframeEdit& edit = outcome.edit;
  v1::KeyframeResult result;
  result.set_acked_seq(edit.node.seq);
  result.set_node_id(edit.node.id.value());
  result.set_map_version(edit.version.id.value());
  *result.mutable_pose() = ToProto(outcome.T_world_node);
  result.set_variance(outcome.variance);
  if (edit.closure && (edit.closure->state == ClosureState::kRejected ||
                       edit.closure->state == ClosureState::kCandidate)) {
    result.set_loop_outcome(v1::LOOP_OUTCOME_CANDIDATES_REJECTED);
  } else if (edit.closure) {
    result.set_loop_outcome(edit.closure->state == ClosureState::kPending
                                ? v1::LOOP_OUTCOME_CLOSURE_PENDING
                                : v1::LOOP_OUTCOME_CLOSURE_ACCEPTED);
    v1::ClosureSummary* summary = result.mutable_closure();
    summary->set_closure_id(edit.closure->id.value());
    summary->set_matched_node(edit.closure->matched.value());
    summary->set_appearance_score(edit.closure->evidence.appearance_score);
    summary->set_distance_m(edit.closure->evidence.distance_m);
    summary->set_matches(edit.closure->evidence.matches);
    summary->set_inliers(edit.closure->evidence.inliers);
    *summary->mutable_relative_pose() = ToProto(edit.closure->evidence.T_matched_query);
    result.set_additional_closures(static_cast<int32_t>(edit.additional_loops.size()));
  } else if (!edit.audit.empty()) {
    result.set_loop_outcome(v1::LOOP_OUTCOME_CANDIDATES_REJECTED);
  } else {
    result.set_loop_outcome(v1::LOOP_OUTCOME_NONE);
  }
  for (const CandidateAudit& audit : edit.audit) {
    if (audit.outcome != AuditOutcome::kRejected && audit.outcome != AuditOutcome::kNotSelected)
      continue;
    v1::CandidateRejection* rejection = result.add_rejections();
    rejection->set_candidate_node(audit.candidate.value());
    rejection->set_stage(AuditStageName(audit.stage));
    rejection->set_reason(audit.reason);
    rejection->set_appearance_score(audit.appearance_score);
  }
  *result.mutable_navigation() = ToProto(outcome.navigation);
  return result;
}

v1::Revocation ToProto(const RestorationRecord& restoration) {
  v1::Revocation revocation;
  for (const ClosureStateChange& change : restoration.revocations) {
    revocation.add_revoked_closures(change.closure.value());
  }
  revocation.set_restored_version(restoration.restored_version.value());
  revocation.set_new_head(restoration.new_head.value());
  revocation.set_replayed_inputs(restoration.replayed_inputs);
  revocation.set_reason(restoration.reason);
  return revocation;
}

}  // namespace loopmap
