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

}  // namespace loopmap
