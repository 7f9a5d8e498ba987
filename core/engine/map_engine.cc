#include "core/engine/map_engine.h"

#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"

namespace loopmap {

MapEngine::MapEngine(std::unique_ptr<MapState> state, const EngineOptions& options,
                     RestorationPoints points, InputDirectives directives)
    : state_(std::move(state)),
      options_(options),
      points_(std::move(points)),
      directives_(std::move(directives)) {}

absl::StatusOr<InputOutcome> MapEngine::Process(PreparedKeyframe& keyframe, int64_t now_micros,
                                                MapHistory& history) {
  if (!usable_) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "map \"%s\": a restoration failed half-way; the map must be rebuilt", state_->name()));
  }
  const KeyframeInput& input = keyframe.input;
  LM_ASSIGN_OR_RETURN(ComputedEdit computed,
                      ComputeKeyframeEdit(*state_, keyframe, options_, now_micros,
                                          directives_.Find(input.robot_id, input.seq)));
  InputOutcome out;
  if (computed.invalidation) {
    // The edit is not applied: the closure's restoration replays the later
    // inputs, this one last (paper §5.3).
    absl::StatusOr<RestorationOutcome> restored =
        Restore(computed.invalidation->closure, "validator", computed.invalidation->reason,
                &keyframe, now_micros, history);
    if (!restored.ok()) {
      usable_ = false;
      return restored.status();
    }
    out.restoration = std::move(restored->record);
    out.steps = std::move(restored->steps);
    return out;
  }
  const double stamp = input.stamp;
  ReplayedStep& step = out.steps.emplace_back();
  step.robot_id = input.robot_id;
  step.seq = input.seq;
  step.stamp = stamp;
  step.trigger = true;
  step.outcome = ApplyComputedKeyframe(*state_, computed, keyframe, options_, points_);
  return out;
}

absl::StatusOr<RollbackOutcome> MapEngine::Rollback(ClosureId closure, const std::string& actor,
                                                    const std::string& reason, bool dry_run,
                                                    int64_t now_micros, MapHistory& history) {
  LM_ASSIGN_OR_RETURN(const ClosureRecord* record, DecidableClosure(closure));
  if (record->state != ClosureState::kAccepted && record->state != ClosureState::kPending) {
    return absl::FailedPreconditionError(
        absl::StrFormat("closure %d of map \"%s\" is %s: only a pending or accepted closure can "
                        "be rolled back",
                        closure.value(), state_->name(), ClosureStateName(record->state)));
  }
  RestorationPoints points = points_;  // Cheap: pending closures only.
  if (!points.contains(closure)) {
    // An accepted closure: its restoration point is the version before it.
    LM_ASSIGN_OR_RETURN(const VersionId parent, history.ParentOf(record->created_version));
    if (!parent.valid()) {
      return absl::FailedPreconditionError(
          absl::StrFormat("closure %d of map \"%s\" was made by the map's first version",
                          closure.value(), state_->name()));
    }
    LM_ASSIGN_OR_RETURN(points[closure], LoadRestorationPoint(history, *state_, parent));
  }
  const std::vector<GraphNode> before = state_->graph().nodes;
  RollbackOutcome out;
  if (dry_run) {
    // The same work on copies: exactly what would change, and nothing does.
    MapEngine copy(std::make_unique<MapState>(*state_), options_, std::move(points), directives_);
    LM_ASSIGN_OR_RETURN(out.restoration,
                        copy.Restore(closure, actor, reason, nullptr, now_micros, history));
    out.moved = DiffNodePoses(before, copy.state_->graph().nodes, options_.rollback_moves);
    return out;
  }
  points_ = std::move(points);
  absl::StatusOr<RestorationOutcome> restored =
      Restore(closure, actor, reason, nullptr, now_micros, history);
  if (!restored.ok()) {
    usable_ = false;
    return restored.status();
  }
  out.restoration = *std::move(restored);
  out.moved = DiffNodePoses(before, state_->graph().nodes, options_.rollback_moves);
  return out;
}

absl::StatusOr<ApprovalOutcome> MapEngine::Approve(ClosureId closure, const std::string& actor,
                                                   const std::string& reason, bool dry_run,
                                                   int64_t now_micros) {
  LM_ASSIGN_OR_RETURN(const ClosureRecord* record, DecidableClosure(closure));
  if (record->state != ClosureState::kPending) {
    return absl::FailedPreconditionError(
        absl::StrFormat("closure %d of map \"%s\" is %s: only a pending closure can be approved",
                        closure.value(), state_->name(), ClosureStateName(record->state)));
  }
  const NodeRecord& query = state_->node(record->query);
  ApprovalOutcome out;
  out.record = {closure, query.robot_id,         query.seq, record->matched, actor,
                reason,  state_->next_version(), now_micros};
  KeyframeEdit& edit = out.edit;
  edit.version.id = out.record.version;
  edit.version.parent = state_->head();
  edit.version.created_micros = now_micros;
  edit.version.cause =
      absl::StrFormat("closure %d approved by %s: %s", closure.value(), actor, reason);
  edit.closure_changes.push_back({closure, ClosureState::kAccepted, actor, "approved: " + reason});

  for (const std::string& robot_id : state_->robot_ids()) {
    const PlannerState& planner = state_->robot(robot_id)->planner;
    if (planner.validation && planner.validation->closure == closure) out.released_robot = robot_id;
  }
  if (dry_run) return out;

  directives_.Approve(query.robot_id, query.seq, {record->matched, actor, reason});
  state_->ApplyClosureDecision(edit.version, edit.closure_changes.front());
  points_.erase(closure);
  // The robot validating it is free: its next keyframe plans as after a
  // validation (the planner leaves active validation when nothing is pending).
  if (!out.released_robot.empty()) {
    PlannerState planner = state_->robot(out.released_robot)->planner;
    planner.validation.reset();
    state_->SetPlannerState(out.released_robot, planner);
  }
  return out;
}

absl::StatusOr<const ClosureRecord*> MapEngine::DecidableClosure(ClosureId closure) const {
  if (!usable_) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "map \"%s\": a restoration failed half-way; the map must be rebuilt", state_->name()));
  }
  const ClosureRecord* record = state_->closure(closure);
  if (record == nullptr) {
    return absl::NotFoundError(
        absl::StrFormat("closure %d not found in map \"%s\"", closure.value(), state_->name()));
  }
  return record;
}

absl::StatusOr<RestorationOutcome> MapEngine::Restore(ClosureId closure, const std::string& actor,
                                                      const std::string& reason,
                                                      const PreparedKeyframe* trigger,
                                                      int64_t now_micros, MapHistory& history) {
  const RestorationRequest request{closure, actor, reason, trigger};
  return RestoreAndReplay(*state_, points_, directives_, history, options_, now_micros, request);
}

}  // namespace loopmap
