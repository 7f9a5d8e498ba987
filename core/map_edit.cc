#include "core/map_edit.h"

namespace loopmap {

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
