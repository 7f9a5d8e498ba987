#include "server/auth/first_admin_token.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "server/auth/token_secret.h"
#include "storage/sqlite/sqlite_token_store.h"

namespace loopmap {
namespace {

class FirstAdminTokenTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("loopmap-first-admin-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    auto store = SqliteTokenStore::Open((dir_ / "map.db").string());
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string ReadSecret() {
    std::ifstream in(path());
    std::string line;
    std::getline(in, line);
    return line;
  }
  std::string path() const { return AdminTokenPath((dir_ / "map.db").string()); }

  std::filesystem::path dir_;
  std::unique_ptr<SqliteTokenStore> store_;
  FakeClock clock_{1'000'000};
};

TEST_F(FirstAdminTokenTest, AnEmptyStoreGetsAnAdminTokenWhoseSecretOnlyTheFileHolds) {
  EXPECT_EQ(path(), (dir_ / "map.db.admin-token").string());
  absl::StatusOr<bool> minted = EnsureFirstAdminToken(*store_, clock_, path());
  ASSERT_TRUE(minted.ok()) << minted.status();
  EXPECT_TRUE(*minted);
  struct stat info;
  ASSERT_EQ(::stat(path().c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600);
  EXPECT_FALSE(std::filesystem::exists(path() + ".tmp"));
  absl::StatusOr<TokenRecord> token = store_->FindToken(Sha256Hex(ReadSecret()));
  ASSERT_TRUE(token.ok()) << token.status();
  EXPECT_EQ(token->name, "admin");
  EXPECT_EQ(token->role, "admin");
  EXPECT_FALSE(token->map_name.has_value());
  EXPECT_EQ(token->created_micros, 1'000'000);
}

TEST_F(FirstAdminTokenTest, AStoreWithAnyTokenKeepsItsFile) {
  ASSERT_TRUE(EnsureFirstAdminToken(*store_, clock_, path()).ok());
  const std::string first = ReadSecret();
  ASSERT_TRUE(store_->RevokeToken("admin", 2).ok());
  absl::StatusOr<bool> again = EnsureFirstAdminToken(*store_, clock_, path());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_FALSE(*again);
  EXPECT_EQ(ReadSecret(), first);
  EXPECT_EQ(*store_->CountTokens(), 1);
}

TEST_F(FirstAdminTokenTest, AStaleFileFromAnotherDatabaseIsReplaced) {
  { std::ofstream(path()) << "lm_stale\n"; }
  ::chmod(path().c_str(), 0644);
  ASSERT_TRUE(EnsureFirstAdminToken(*store_, clock_, path()).ok());
  EXPECT_NE(ReadSecret(), "lm_stale");
  struct stat info;
  ASSERT_EQ(::stat(path().c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600);
  EXPECT_TRUE(store_->FindToken(Sha256Hex(ReadSecret())).ok());
}

TEST_F(FirstAdminTokenTest, AnUnwritableDirectoryFailsAndStoresNoToken) {
  absl::StatusOr<bool> minted =
      EnsureFirstAdminToken(*store_, clock_, (dir_ / "missing" / "x.admin-token").string());
  EXPECT_FALSE(minted.ok());
  EXPECT_NE(minted.status().message().find("missing"), absl::string_view::npos);
  EXPECT_EQ(*store_->CountTokens(), 0);
}

}  // namespace
}  // namespace loopmap
