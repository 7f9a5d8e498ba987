#include "server/auth/access_policy.h"

#include <gtest/gtest.h>

namespace loopmap {
namespace {

Principal Token(Role role, std::optional<std::string> map = std::nullopt) {
  return {.name = "t", .role = role, .map = std::move(map)};
}

TEST(AccessPolicyTest, EachRoleMayDoWhatTheRoleBeforeItMayAndItsOwn) {
  const Action actions[] = {Action::kRead, Action::kStream, Action::kDecide, Action::kCreateMap,
                            Action::kManageTokens};
  // Rows: robot, operator, admin; columns: the actions above.
  const bool allowed[3][5] = {{true, true, false, false, false},
                              {true, true, true, false, false},
                              {true, true, true, true, true}};
  const Role roles[] = {Role::kRobot, Role::kOperator, Role::kAdmin};
  for (int r = 0; r < 3; ++r) {
    for (int a = 0; a < 5; ++a) {
      const absl::Status status = Authorize(Token(roles[r]), actions[a], "lab");
      EXPECT_EQ(status.ok(), allowed[r][a]) << RoleName(roles[r]) << " " << ActionName(actions[a]);
      if (!status.ok()) {
        EXPECT_TRUE(absl::IsPermissionDenied(status));
        EXPECT_NE(status.message().find("needs role"), absl::string_view::npos) << status;
      }
    }
  }
}

TEST(AccessPolicyTest, AScopedTokenActsOnItsMapOnlyAndCannotMintTokens) {
  const Principal robot = Token(Role::kRobot, "a");
  EXPECT_TRUE(Authorize(robot, Action::kStream, "a").ok());
  const absl::Status other = Authorize(robot, Action::kRead, "b");
  EXPECT_TRUE(absl::IsPermissionDenied(other));
  EXPECT_EQ(other.message(), "token \"t\" is scoped to map \"a\", not \"b\"");
  EXPECT_TRUE(InScope(robot, "a"));
  EXPECT_FALSE(InScope(robot, "b"));
  EXPECT_TRUE(InScope(Token(Role::kRobot), "b"));
  // Listing maps names no map: allowed, filtered by InScope.
  EXPECT_TRUE(Authorize(robot, Action::kRead, "").ok());
  const Principal admin = Token(Role::kAdmin, "a");
  EXPECT_TRUE(Authorize(admin, Action::kCreateMap, "a").ok());
  EXPECT_FALSE(Authorize(admin, Action::kCreateMap, "b").ok());
  EXPECT_TRUE(absl::IsPermissionDenied(Authorize(admin, Action::kManageTokens, "")));
  EXPECT_TRUE(Authorize(Token(Role::kAdmin), Action::kManageTokens, "").ok());
}

TEST(AccessPolicyTest, RolesParseByNameAndAnythingElseNamesTheField) {
  for (Role role : {Role::kRobot, Role::kOperator, Role::kAdmin}) {
    absl::StatusOr<Role> parsed = ParseRole(RoleName(role));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, role);
  }
  absl::StatusOr<Role> bad = ParseRole("root", "token.role");
  EXPECT_TRUE(absl::IsInvalidArgument(bad.status()));
  EXPECT_EQ(bad.status().message(), "token.role must be robot, operator or admin, got \"root\"");
  EXPECT_FALSE(ParseRole("Admin").ok());
}

}  // namespace
}  // namespace loopmap
