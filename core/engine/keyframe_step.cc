#include "core/engine/keyframe_step.h"

#include <cmath>
#include <utility>

namespace loopmap {

KeyframeOutcome ApplyComputedKeyframe(MapState& state, ComputedEdit& computed,
                                      PreparedKeyframe& keyframe, const EngineOptions& options,
                                      RestorationPoints& points, bool decide_navigation) {
  const KeyframeEdit& edit = computed.edit;
  const KeyframeInput& input = keyframe.input;
  if (edit.closure && edit.closure->state == ClosureState::kPending) {
    points[edit.closure->id] = state.MakeRestorationPoint();
  }
  // Applied before the commit so the next keyframe of the batch sees it;
  // nothing is acked or published until the commit succeeds.
  state.Apply(edit, TakeDescriptors(computed, keyframe));
  if (computed.belief) state.SetBelief(input.robot_id, *computed.belief);
  std::optional<NodeId> closed_with;
  if (edit.closure && edit.closure->state == ClosureState::kAccepted) {
    closed_with = edit.closure->matched;
  }
  for (const ClosureStateChange& change : edit.closure_changes) {
    if (change.to != ClosureState::kAccepted) continue;
    points.erase(change.closure);
    // A validated closure is a valid closure at its matched node.
    if (const ClosureRecord* validated = state.closure(change.closure); validated != nullptr) {
      closed_with = validated->matched;
    }
  }

  PlannerState previous = state.robot(input.robot_id)->planner;
  previous.validation = computed.validation;
  const PlannerInput planner_input{state.graph(),
                                   edit.node.id,
                                   edit.odometry_edge ? std::hypot(edit.odometry_edge->T_from_to.x,
                                                                   edit.odometry_edge->T_from_to.y)
                                                      : 0.0,
                                   closed_with,
                                   input.frontier_headings,
                                   decide_navigation};
  KeyframeOutcome outcome;
  outcome.navigation = PlanNextStep(previous, planner_input, options.planner);
  state.SetPlannerState(input.robot_id, outcome.navigation.state);
  const GraphNode& node = state.graph().nodes[static_cast<size_t>(edit.node.id.value())];
  outcome.T_world_node = node.T_world_node;
  outcome.variance = node.variance;
  outcome.edit = std::move(computed.edit);
  return outcome;
}

}  // namespace loopmap
