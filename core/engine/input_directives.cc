#include "core/engine/input_directives.h"

namespace loopmap {

void InputDirectives::ForceNoClosure(const std::string& robot_id, int64_t seq, std::string reason) {
  directives_[{robot_id, seq}].no_closure = std::move(reason);
}

void InputDirectives::Approve(const std::string& robot_id, int64_t seq, ApprovedClosure approval) {
  directives_[{robot_id, seq}].approved = std::move(approval);
}

InputDirective InputDirectives::Find(const std::string& robot_id, int64_t seq) const {
  auto it = directives_.find(std::make_pair(robot_id, seq));
  if (it == directives_.end()) return {};
  return it->second;
}

}  // namespace loopmap
