// Statement: what binds and what a bound value reads back as, on a real
// in-memory SQLite database.
#include "storage/sqlite/sqlite_statement.h"

#include <sqlite3.h>

#include <memory>
#include <string>
#include <utility>

#include "gtest/gtest.h"

namespace loopmap::sqlite_internal {
namespace {

// Text and blobs are bound without a copy (SQLITE_STATIC), so a temporary
// string must not bind: it would be gone before Step() reads it.
template <typename T>
concept BindsText = requires(Statement& s, T&& value) {
  s.BindText(1, std::forward<T>(value));
};
template <typename T>
concept BindsBlob = requires(Statement& s, T&& value) {
  s.BindBlob(1, std::forward<T>(value));
};
static_assert(!BindsText<std::string>, "a temporary string must not bind");
static_assert(!BindsBlob<std::string>, "a temporary string must not bind");
static_assert(BindsText<const std::string&>);
static_assert(BindsText<std::string&>);
static_assert(BindsText<const char*>);
static_assert(BindsText<absl::string_view>);
static_assert(BindsBlob<const std::string&>);

TEST(StatementTest, BoundTextAndBlobReadBackAsBound) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(":memory:", &db), SQLITE_OK);
  std::unique_ptr<sqlite3, int (*)(sqlite3*)> closer(db, sqlite3_close);
  absl::StatusOr<std::unique_ptr<Statement>> s = Statement::Prepare(db, "SELECT ?1, ?2, ?3");
  ASSERT_TRUE(s.ok()) << s.status();
  const std::string text = "kept alive by the caller";
  const std::string blob("\0binary\xff", 8);
  (*s)->BindText(1, text);
  (*s)->BindText(2, "literal");
  (*s)->BindBlob(3, blob);
  absl::StatusOr<bool> row = (*s)->Step();
  ASSERT_TRUE(row.ok()) << row.status();
  ASSERT_TRUE(*row);
  EXPECT_EQ((*s)->Text(0), text);
  EXPECT_EQ((*s)->Text(1), "literal");
  EXPECT_EQ((*s)->Blob(2), blob);
}

}  // namespace
}  // namespace loopmap::sqlite_internal
