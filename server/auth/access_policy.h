// Access policy: what each role may do, on which maps.
//
// Three roles, each allowed everything the one before it is:
//   robot    — stream keyframes to and read (graph, versions, closures,
//              navigation, diffs) the maps it is scoped to;
//   operator — also decide on closures: roll back (dry runs too, which show
//              what a decision would do), and later approve, reject, exclude;
//   admin    — also create maps and manage tokens.
// A token scoped to one map may act on that map only, whatever its role; an
// unscoped token on every map. Map creation by a scoped admin is allowed for
// its own map's name only. Pure: no I/O, no clock.
#ifndef LOOPMAP_SERVER_AUTH_ACCESS_POLICY_H_
#define LOOPMAP_SERVER_AUTH_ACCESS_POLICY_H_

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace loopmap {

enum class Role { kRobot = 1, kOperator = 2, kAdmin = 3 };

// "robot", "operator", "admin".
absl::string_view RoleName(Role role);
// INVALID_ARGUMENT naming `field` for anything else.
absl::StatusOr<Role> ParseRole(absl::string_view text, absl::string_view field = "role");

enum class Action {
  kRead,    // Maps, graphs, versions, closures, navigation, diffs.
  kStream,  // Keyframes.
  kDecide,  // Roll back (and its dry run) a closure.
  kCreateMap,
  kDeleteMap,     // With everything in it; its scoped tokens are revoked.
  kManageTokens,  // Create, list and revoke tokens.
};

absl::string_view ActionName(Action action);

// Who is calling: a token's name, role and scope.
struct Principal {
  std::string name;
  Role role = Role::kRobot;
  std::optional<std::string> map;  // Absent: every map.
};

// The least role that may take `action`.
Role MinimumRole(Action action);

// OK, or PERMISSION_DENIED saying which token, role and action on which map.
// `map` is the map acted on; empty for actions on no one map (listing maps,
// managing tokens), which a scoped token may still take when its role allows
// (ListMaps then shows only its map; see InScope).
absl::Status Authorize(const Principal& principal, Action action, absl::string_view map);

// Whether `principal` may see `map` at all (ListMaps filters by this).
bool InScope(const Principal& principal, absl::string_view map);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_AUTH_ACCESS_POLICY_H_
