// SqliteTokenStore on a real file: what is stored, what is refused (by field,
// changing nothing), what survives a reopen, and a version 4 database
// migrated to hold tokens beside its maps.
#include "storage/sqlite/sqlite_token_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "storage/sqlite/embedded_migrations.h"
#include "storage/sqlite/schema_migrator.h"
#include "storage/sqlite/sqlite_connection.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap {
namespace {

using ::testing::HasSubstr;

constexpr char kHashA[] = "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa";
constexpr char kHashB[] = "bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb";

TokenRecord Robot(const std::string& name, std::optional<std::string> map = "lab") {
  TokenRecord token;
  token.name = name;
  token.role = "robot";
  token.map_name = std::move(map);
  token.created_micros = 100;
  return token;
}

class SqliteTokenStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           absl::StrCat("sqlite_tokens_", getpid(), "_",
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "map.db").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<SqliteTokenStore> Open() {
    auto store = SqliteTokenStore::Open(path_);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(SqliteTokenStoreTest, StoresFindsListsAndRevokesAndSurvivesAReopen) {
  {
    auto store = Open();
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->AddToken(Robot("r1"), kHashA).ok());
    TokenRecord ops = Robot("ops", std::nullopt);
    ops.role = "operator";
    ops.expires_micros = 5000;
    ASSERT_TRUE(store->AddToken(ops, kHashB).ok());
    ASSERT_TRUE(store->RevokeToken("r1", 777).ok());
  }
  auto store = Open();
  ASSERT_NE(store, nullptr);
  absl::StatusOr<TokenRecord> r1 = store->FindToken(kHashA);
  ASSERT_TRUE(r1.ok()) << r1.status();
  EXPECT_EQ(r1->name, "r1");
  EXPECT_EQ(r1->role, "robot");
  EXPECT_EQ(r1->map_name, "lab");
  EXPECT_EQ(r1->created_micros, 100);
  EXPECT_FALSE(r1->expires_micros.has_value());
  EXPECT_EQ(r1->revoked_micros, 777);
  absl::StatusOr<TokenRecord> ops = store->FindToken(kHashB);
  ASSERT_TRUE(ops.ok());
  EXPECT_FALSE(ops->map_name.has_value());
  EXPECT_EQ(ops->expires_micros, 5000);
  EXPECT_FALSE(ops->revoked_micros.has_value());
  EXPECT_TRUE(absl::IsNotFound(store->FindToken(std::string(64, 'c')).status()));
  absl::StatusOr<std::vector<TokenRecord>> all = store->ListTokens();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "ops");  // By name.
  EXPECT_EQ((*all)[1].name, "r1");
  EXPECT_EQ(*store->CountTokens(), 2);
}

TEST_F(SqliteTokenStoreTest, BadTokensAreRefusedByFieldAndChangeNothing) {
  auto store = Open();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->AddToken(Robot("r1"), kHashA).ok());
  struct Case {
    TokenRecord token;
    std::string hash;
    absl::StatusCode code;
    std::string field;
  };
  TokenRecord bad_role = Robot("r2");
  bad_role.role = "root";
  const Case cases[] = {
      {Robot(""), kHashB, absl::StatusCode::kInvalidArgument, "token.name"},
      {bad_role, kHashB, absl::StatusCode::kInvalidArgument, "token.role"},
      {Robot("r2", ""), kHashB, absl::StatusCode::kInvalidArgument, "token.map_name"},
      {Robot("r2"), "ABC", absl::StatusCode::kInvalidArgument, "secret_sha256"},
      {Robot("r2"), std::string(64, 'A'), absl::StatusCode::kInvalidArgument, "secret_sha256"},
      {Robot("r1"), kHashB, absl::StatusCode::kAlreadyExists, "token.name"},
  };
  for (const Case& c : cases) {
    const absl::Status status = store->AddToken(c.token, c.hash);
    EXPECT_EQ(status.code(), c.code) << status;
    EXPECT_THAT(std::string(status.message()), HasSubstr(c.field));
  }
  // The same secret twice is the database's UNIQUE constraint.
  EXPECT_FALSE(store->AddToken(Robot("r3"), kHashA).ok());
  EXPECT_EQ(*store->CountTokens(), 1);
  const absl::Status unknown = store->RevokeToken("nobody", 1);
  EXPECT_TRUE(absl::IsNotFound(unknown));
  EXPECT_THAT(std::string(unknown.message()), HasSubstr("\"nobody\""));
  ASSERT_TRUE(store->RevokeToken("r1", 5).ok());
  EXPECT_TRUE(absl::IsFailedPrecondition(store->RevokeToken("r1", 9)));
  EXPECT_EQ(store->FindToken(kHashA)->revoked_micros, 5);  // Kept the first.
}

TEST_F(SqliteTokenStoreTest, AVersionFourDatabaseGainsTokensAndKeepsItsMaps) {
  {
    auto db =
        sqlite_internal::Connection::Open(path_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, 1000);
    ASSERT_TRUE(db.ok()) << db.status();
    ASSERT_TRUE(
        sqlite_internal::MigrateSchema(**db, sqlite_internal::EmbeddedMigrations().first(4)).ok());
    ASSERT_TRUE(
        (*db)->Exec("INSERT INTO maps (map_id, name, created_micros) VALUES (1, 'lab', 1)").ok());
  }
  auto tokens = Open();
  ASSERT_NE(tokens, nullptr);
  EXPECT_EQ(*tokens->CountTokens(), 0);
  ASSERT_TRUE(tokens->AddToken(Robot("r1"), kHashA).ok());
  // The map store opens the same file beside it.
  auto maps = SqliteMapStore::Open(path_, {});
  ASSERT_TRUE(maps.ok()) << maps.status();
  absl::StatusOr<MapRecord> lab = (*maps)->GetMap("lab");
  EXPECT_TRUE(lab.ok()) << lab.status();
  EXPECT_EQ(tokens->FindToken(kHashA)->name, "r1");
}

}  // namespace
}  // namespace loopmap
