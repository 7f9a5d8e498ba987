#include "server/auth/access_policy.h"

#include "absl/strings/str_cat.h"

namespace loopmap {

absl::string_view RoleName(Role role) {
  switch (role) {
    case Role::kRobot:
      return "robot";
    case Role::kOperator:
      return "operator";
    case Role::kAdmin:
      return "admin";
  }
  return "unknown";
}

absl::StatusOr<Role> ParseRole(absl::string_view text, absl::string_view field) {
  for (Role role : {Role::kRobot, Role::kOperator, Role::kAdmin}) {
    if (text == RoleName(role)) return role;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, " must be robot, operator or admin, got \"", text, "\""));
}

absl::string_view ActionName(Action action) {
  switch (action) {
    case Action::kRead:
      return "read";
    case Action::kStream:
      return "stream keyframes to";
    case Action::kDecide:
      return "decide on closures of";
    case Action::kCreateMap:
      return "create";
    case Action::kDeleteMap:
      return "delete";
    case Action::kManageTokens:
      return "manage tokens";
  }
  return "unknown";
}

Role MinimumRole(Action action) {
  switch (action) {
    case Action::kRead:
    case Action::kStream:
      return Role::kRobot;
    case Action::kDecide:
      return Role::kOperator;
    case Action::kCreateMap:
    case Action::kDeleteMap:
    case Action::kManageTokens:
      return Role::kAdmin;
  }
  return Role::kAdmin;
}

bool InScope(const Principal& principal, absl::string_view map) {
  return !principal.map.has_value() || *principal.map == map;
}

absl::Status Authorize(const Principal& principal, Action action, absl::string_view map) {
  const Role needed = MinimumRole(action);
  if (static_cast<int>(principal.role) < static_cast<int>(needed)) {
    return absl::PermissionDeniedError(absl::StrCat(
        "token \"", principal.name, "\" (role ", RoleName(principal.role), ") may not ",
        ActionName(action), map.empty() ? "" : absl::StrCat(" map \"", map, "\""), ": needs role ",
        RoleName(needed)));
  }
  if (!map.empty() && !InScope(principal, map)) {
    return absl::PermissionDeniedError(absl::StrCat("token \"", principal.name,
                                                    "\" is scoped to map \"", *principal.map,
                                                    "\", not \"", map, "\""));
  }
  if (action == Action::kManageTokens && principal.map.has_value()) {
    // Tokens span maps: a scoped admin could mint itself an unscoped one.
    return absl::PermissionDeniedError(
        absl::StrCat("token \"", principal.name, "\" is scoped to map \"", *principal.map,
                     "\"; managing tokens needs an unscoped admin token"));
  }
  return absl::OkStatus();
}

}  // namespace loopmap
