// A MapSession on a fresh SQLite file, for tests that drive the engine
// through the real session (group commit, journal, restart) with keyframes
// they build themselves. SetUp creates the file and the map "lab"; Reopen
// (re)starts the session from the file with options_, as loopmapd's restart
// would; Submit sends one keyframe as the stream does and waits for its ack.
#ifndef LOOPMAP_SERVER_TESTING_SQLITE_SESSION_TEST_H_
#define LOOPMAP_SERVER_TESTING_SQLITE_SESSION_TEST_H_

#include <unistd.h>

#include <filesystem>
#include <future>
#include <memory>
#include <vector>

#include "absl/strings/str_format.h"
#include "base/clock.h"
#include "core/engine/prepare_keyframe.h"
#include "gtest/gtest.h"
#include "server/map_session.h"
#include "server/proto_convert.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap::testing {

class SqliteSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() /
            absl::StrFormat("loopmap-session-%d-%s.db", getpid(),
                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove(path_);
    auto store = SqliteMapStore::Open(path_.string(), SqliteOptions{});
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
    auto map = store_->CreateMap("lab", "");
    ASSERT_TRUE(map.ok()) << map.status();
    map_ = *map;
  }
  void TearDown() override {
    session_.reset();
    store_.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::filesystem::remove(path_.string() + suffix);
    }
  }

  void Reopen() {
    session_.reset();
    auto session = MapSession::Open(store_.get(), map_, options_, &clock_);
    ASSERT_TRUE(session.ok()) << session.status();
    session_ = *std::move(session);
  }

  // Prepared and submitted like a streamed keyframe; the ack, or why not.
  absl::StatusOr<v1::KeyframeResult> Submit(const v1::Keyframe& keyframe) {
    absl::StatusOr<PreparedKeyframe> prepared =
        PrepareKeyframe(FromProto(keyframe), options_.engine);
    if (!prepared.ok()) return prepared.status();
    std::promise<absl::StatusOr<v1::KeyframeResult>> promise;
    session_->Submit(
        *std::move(prepared), keyframe.SerializeAsString(),
        [&](absl::StatusOr<v1::KeyframeResult> r) { promise.set_value(std::move(r)); });
    return promise.get_future().get();
  }

  std::vector<ClosureRecord> Closures() {
    auto closures = store_->ListClosures(map_.id);
    EXPECT_TRUE(closures.ok()) << closures.status();
    return closures.ok() ? *closures : std::vector<ClosureRecord>();
  }

  std::filesystem::path path_;
  std::unique_ptr<SqliteMapStore> store_;
  MapRecord map_;
  MapSessionOptions options_;
  FakeClock clock_{1'000'000};
  std::unique_ptr<MapSession> session_;
};

}  // namespace loopmap::testing

#endif  // LOOPMAP_SERVER_TESTING_SQLITE_SESSION_TEST_H_
