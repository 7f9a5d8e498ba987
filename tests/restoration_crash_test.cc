// Crashes aimed at the write path's fault points (base/fault_injection.h)
// through the real loopmapd on a SQLite file, killed by faulty_loopmapd's
// injector exactly there: `kill -9` while a rollback + replay is computed
// leaves the map at the old state, the robot's re-sent keyframe restores it
// after the restart, and the result is the one an uninterrupted server
// reaches; `kill -9` after a commit but before its ack loses nothing, and the
// re-sent keyframe gets its stored ack back. The operator CLI (versions,
// diff, rollback --dry-run) reads and rolls back the same map.
#include <signal.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "client/map_client.h"
#include "gtest/gtest.h"
#include "server/testing/test_images.h"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::RunLoopmap;
using ::loopmap::testing::TempDir;

// Around a 4 x 4 m square showing places 0..15, back at the start seeing
// place 0 (a closure with node 0, pending since every image closure is held
// for validation here), then one metre on seeing place 9 from across the
// square: the closure was false. 18 keyframes.
std::vector<v1::Keyframe> SquareWithAFalseRevisit(const std::string& map) {
  std::vector<uint32_t> places;
  for (uint32_t p = 0; p < 16; ++p) places.push_back(p);
  places.push_back(0);
  places.push_back(9);
  std::vector<v1::Keyframe> keyframes;
  double tx = 0, ty = 0, tt = 0, ox = 0, oy = 0, ot = 0;
  for (size_t i = 0; i < places.size(); ++i) {
    v1::Keyframe k;
    k.set_map(map);
    k.set_robot_id("r1");
    k.set_seq(static_cast<int64_t>(i) + 1);
    k.set_stamp(static_cast<double>(i + 1));
    k.mutable_odometry()->set_x(ox);
    k.mutable_odometry()->set_y(oy);
    k.mutable_odometry()->set_theta(ot);
    const int shift = static_cast<int>(std::lround(tt * 320 / (2 * std::numbers::pi)));
    k.set_image(testing::EncodePng(testing::ShiftColumns(testing::PlaceImage(places[i]), shift)));
    k.set_panoramic(true);
    keyframes.push_back(k);
    const double turn = (i + 1) % 4 == 0 ? std::numbers::pi / 2 : 0.0;
    tx += std::cos(tt);
    ty += std::sin(tt);
    tt += turn;
    ox += std::cos(ot);
    oy += std::sin(ot);
    ot += turn + 0.01;  // 0.01 rad/m heading bias.
  }
  return keyframes;
}

std::vector<v1::KeyframeResult> Stream(MapClient& client, const std::vector<v1::Keyframe>& all,
                                       size_t begin, size_t end, StreamSummary* summary = nullptr) {
  std::vector<v1::KeyframeResult> acks;
  size_t next = begin;
  StreamSummary s = client.StreamKeyframes(
      [&](v1::Keyframe* k) {
        if (next >= end) return false;
        *k = all[next++];
        return true;
      },
      [&](const v1::KeyframeResult& ack) { acks.push_back(ack); }, 1);
  if (summary != nullptr) *summary = s;
  return acks;
}

std::vector<std::array<double, 4>> HeadPoses(MapClient& client, const std::string& map) {
  absl::StatusOr<FullGraph> graph = client.GetGraph(map);
  EXPECT_TRUE(graph.ok()) << graph.status();
  std::vector<std::array<double, 4>> poses;
  if (!graph.ok()) return poses;
  for (const v1::GraphNode& node : graph->nodes) {
    poses.push_back(
        {static_cast<double>(node.id()), node.pose().x(), node.pose().y(), node.pose().theta()});
  }
  return poses;
}

class RestorationCrashTest : public ::testing::Test {
 protected:
  // `faults`: faulty_loopmapd's flags (--crash-at POINT ...); empty: loopmapd.
  absl::StatusOr<std::unique_ptr<LoopmapdProcess>> Start(const std::string& db,
                                                         std::vector<std::string> faults = {}) {
    LoopmapdOptions options;
    options.db = dir_.path() / db;
    if (!faults.empty()) options.binary = testing::BinaryPath("faulty_loopmapd");
    // Every closure is pending; any verified match (the detector's 20) judges it.
    options.extra_flags = {"--uncertain-below-inliers", "100000", "--validating-min-inliers", "20"};
    options.extra_flags.insert(options.extra_flags.end(), faults.begin(), faults.end());
    return LoopmapdProcess::Start(options);
  }
  TempDir dir_;
};

TEST_F(RestorationCrashTest, KillDuringReplayLeavesTheOldMapAndTheResentKeyframeRestoresIt) {
  const std::vector<v1::Keyframe> keyframes = SquareWithAFalseRevisit("lab");

  // Reference: an uninterrupted server.
  auto reference = Start("reference.db");
  ASSERT_TRUE(reference.ok()) << reference.status();
  MapClient reference_client((*reference)->NewChannel());
  ASSERT_TRUE(reference_client.CreateMap("lab").ok());
  const std::vector<v1::KeyframeResult> reference_acks =
      Stream(reference_client, keyframes, 0, keyframes.size());
  ASSERT_EQ(reference_acks.size(), keyframes.size());
  ASSERT_TRUE(reference_acks.back().has_revocation()) << reference_acks.back().DebugString();
  const auto reference_poses = HeadPoses(reference_client, "lab");

  // The crash: the server dies once the replay is computed, before it commits.
  auto server = Start("crash.db", {"--crash-at", "restoration_computed"});
  ASSERT_TRUE(server.ok()) << server.status();
  {
    MapClient client((*server)->NewChannel());
    ASSERT_TRUE(client.CreateMap("lab").ok());
    StreamSummary summary;
    const std::vector<v1::KeyframeResult> acks =
        Stream(client, keyframes, 0, keyframes.size(), &summary);
    EXPECT_EQ(acks.size(), keyframes.size() - 1) << summary.status;
    ASSERT_FALSE(acks.empty());
    EXPECT_EQ(acks.back().loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  }
  absl::StatusOr<testing::ExitStatus> exit = (*server)->Wait(std::chrono::seconds(30));
  ASSERT_TRUE(exit.ok()) << exit.status();
  EXPECT_EQ(exit->signal, SIGKILL) << exit->ToString();

  // After the restart (a plain loopmapd): the old state, whole (closure
  // pending, nothing abandoned).
  server = Start("crash.db");
  ASSERT_TRUE(server.ok()) << server.status();
  MapClient client((*server)->NewChannel());
  auto closures = client.ListClosures("lab");
  ASSERT_TRUE(closures.ok()) << closures.status();
  ASSERT_EQ(closures->size(), 1u);
  EXPECT_EQ((*closures)[0].state(), v1::CLOSURE_STATE_PENDING);
  auto versions = client.ListVersions("lab");
  ASSERT_TRUE(versions.ok());
  for (const v1::VersionInfo& version : *versions) EXPECT_EQ(version.state(), "active");
  EXPECT_EQ(HeadPoses(client, "lab").size(), keyframes.size() - 1);

  // The robot re-sends what was not acked; the restoration runs again.
  const std::vector<v1::KeyframeResult> resent =
      Stream(client, keyframes, keyframes.size() - 1, keyframes.size());
  ASSERT_EQ(resent.size(), 1u);
  ASSERT_TRUE(resent[0].has_revocation()) << resent[0].DebugString();
  EXPECT_EQ(resent[0].revocation().revoked_closures_size(), 1);
  EXPECT_EQ(HeadPoses(client, "lab"), reference_poses);
  closures = client.ListClosures("lab");
  ASSERT_TRUE(closures.ok());
  EXPECT_EQ((*closures)[0].state(), v1::CLOSURE_STATE_REVOKED);

  // The operator's view of it.
  auto listed = RunLoopmap((*server)->address(), {"versions", "--map", "lab"}, dir_.path());
  ASSERT_TRUE(listed.ok() && listed->status.success()) << (listed.ok() ? listed->err : "");
  EXPECT_NE(listed->out.find("abandoned"), std::string::npos) << listed->out;
  const std::string restored = std::to_string(resent[0].revocation().restored_version());
  auto diff =
      RunLoopmap((*server)->address(), {"diff", "--map", "lab", restored, "--json"}, dir_.path());
  ASSERT_TRUE(diff.ok() && diff->status.success()) << (diff.ok() ? diff->err : "");
  EXPECT_NE(diff->out.find("\"nodes_added\": \"2\""), std::string::npos) << diff->out;
}

TEST_F(RestorationCrashTest, KillAfterACommitBeforeItsAckLosesNothingAndTheResendGetsTheAck) {
  std::vector<v1::Keyframe> keyframes = SquareWithAFalseRevisit("lab");
  keyframes.resize(8);
  auto reference = Start("reference.db");
  ASSERT_TRUE(reference.ok()) << reference.status();
  MapClient reference_client((*reference)->NewChannel());
  ASSERT_TRUE(reference_client.CreateMap("lab").ok());
  const std::vector<v1::KeyframeResult> reference_acks =
      Stream(reference_client, keyframes, 0, keyframes.size());
  ASSERT_EQ(reference_acks.size(), keyframes.size());

  // One keyframe in flight, so one commit per keyframe: the map's creation is
  // not a batch commit, and the fifth keyframe's commit is durable when the
  // server dies, its ack never sent.
  auto server = Start("crash.db", {"--crash-at", "after_commit", "--crash-after", "4"});
  ASSERT_TRUE(server.ok()) << server.status();
  {
    MapClient client((*server)->NewChannel());
    ASSERT_TRUE(client.CreateMap("lab").ok());
    StreamSummary summary;
    EXPECT_EQ(Stream(client, keyframes, 0, keyframes.size(), &summary).size(), 4u)
        << summary.status;
  }
  absl::StatusOr<testing::ExitStatus> exit = (*server)->Wait(std::chrono::seconds(30));
  ASSERT_TRUE(exit.ok()) << exit.status();
  EXPECT_EQ(exit->signal, SIGKILL) << exit->ToString();

  server = Start("crash.db");
  ASSERT_TRUE(server.ok()) << server.status();
  MapClient client((*server)->NewChannel());
  EXPECT_EQ(HeadPoses(client, "lab").size(), 5u) << "the unacked commit is durable";
  // The robot re-sends from its first unacked keyframe: the stored one is
  // answered from the journal (same node), the rest are new.
  const std::vector<v1::KeyframeResult> resent = Stream(client, keyframes, 4, keyframes.size());
  ASSERT_EQ(resent.size(), keyframes.size() - 4);
  for (size_t i = 0; i < resent.size(); ++i) {
    EXPECT_EQ(resent[i].node_id(), reference_acks[4 + i].node_id()) << i;
  }
  EXPECT_EQ(HeadPoses(client, "lab"), HeadPoses(reference_client, "lab"));
}

TEST_F(RestorationCrashTest, RollbackDryRunThroughTheCliChangesNothing) {
  std::vector<v1::Keyframe> keyframes = SquareWithAFalseRevisit("lab");
  keyframes.pop_back();  // Stop with the closure pending.
  auto server = Start("rollback.db");
  ASSERT_TRUE(server.ok()) << server.status();
  MapClient client((*server)->NewChannel());
  ASSERT_TRUE(client.CreateMap("lab").ok());
  ASSERT_EQ(Stream(client, keyframes, 0, keyframes.size()).size(), keyframes.size());
  const auto before = HeadPoses(client, "lab");
  const std::string address = (*server)->address();

  auto dry =
      RunLoopmap(address, {"rollback", "--map", "lab", "--closure", "1", "--dry-run"}, dir_.path());
  ASSERT_TRUE(dry.ok() && dry->status.success()) << (dry.ok() ? dry->err : "");
  EXPECT_NE(dry->out.find("would roll back closure 1"), std::string::npos) << dry->out;
  EXPECT_NE(dry->out.find("closures revoked: 1"), std::string::npos) << dry->out;
  EXPECT_EQ(HeadPoses(client, "lab"), before);
  EXPECT_EQ((*client.ListClosures("lab"))[0].state(), v1::CLOSURE_STATE_PENDING);

  auto real = RunLoopmap(
      address, {"rollback", "--map", "lab", "--closure", "1", "--operator", "ana"}, dir_.path());
  ASSERT_TRUE(real.ok() && real->status.success()) << (real.ok() ? real->err : "");
  EXPECT_NE(real->out.find("rolled back closure 1"), std::string::npos) << real->out;
  EXPECT_EQ((*client.ListClosures("lab"))[0].state(), v1::CLOSURE_STATE_REVOKED);
  // Bad input names the field and changes nothing.
  auto bad = RunLoopmap(address, {"rollback", "--map", "lab", "--closure", "x"}, dir_.path());
  ASSERT_TRUE(bad.ok());
  EXPECT_FALSE(bad->status.success());
  EXPECT_NE(bad->err.find("--closure"), std::string::npos) << bad->err;
  auto again = RunLoopmap(address, {"rollback", "--map", "lab", "--closure", "1"}, dir_.path());
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->status.success());
  EXPECT_NE(again->err.find("revoked"), std::string::npos) << again->err;
}

}  // namespace
}  // namespace loopmap
