// InputDirectives: what operators and restorations decided about particular
// inputs, which every later replay of those inputs must honour. An input is
// named by its robot and sequence number, the only names that survive a
// replay (node and closure ids are reassigned when the map is rebuilt).
//
//   no closure  a restoration invalidated the closure the input made: its
//               replay runs detection for the audit but closes nothing;
//   approved    an operator approved the pending closure it made: a replay
//               that closes it with the same matched node accepts it at once.
//
// Thread-safety: none; the map's single writer owns it.
#ifndef LOOPMAP_CORE_ENGINE_INPUT_DIRECTIVES_H_
#define LOOPMAP_CORE_ENGINE_INPUT_DIRECTIVES_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "base/strong_id.h"

namespace loopmap {

struct ApprovedClosure {
  NodeId matched;
  std::string actor;  // "operator:<name>".
  std::string reason;
};

// What holds for one input. No closure wins over an approval: an operator
// who rolls back an approved closure has changed their mind.
struct InputDirective {
  std::optional<std::string> no_closure;  // The reason.
  std::optional<ApprovedClosure> approved;
};

class InputDirectives {
 public:
  void ForceNoClosure(const std::string& robot_id, int64_t seq, std::string reason);
  void Approve(const std::string& robot_id, int64_t seq, ApprovedClosure approval);
  InputDirective Find(const std::string& robot_id, int64_t seq) const;

 private:
  absl::flat_hash_map<std::pair<std::string, int64_t>, InputDirective> directives_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_INPUT_DIRECTIVES_H_
