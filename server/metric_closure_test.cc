// Metric closures from panorama depth through a real session on a SQLite
// file: the simulator's renderer draws what a robot sees in the "loop" world
// (texture on the walls, per-column depth), the robot drives down a corridor
// and comes back 0.4 m to one side facing the other way, and every closure
// must carry the true relative pose, not "on the matched node". A restart in
// between checks that depth stored with the nodes comes back from SQLite.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "absl/strings/str_format.h"
#include "client/sim/renderer.h"
#include "client/sim/world.h"
#include "gtest/gtest.h"
#include "server/map_session.h"
#include "server/proto_convert.h"
#include "server/testing/sqlite_session_test.h"
#include "server/testing/test_images.h"

namespace loopmap {
namespace {

class MetricClosureTest : public testing::SqliteSessionTest {
 protected:
  void SetUp() override {
    SqliteSessionTest::SetUp();
    auto world = sim::MakeWorld("loop");
    ASSERT_TRUE(world.ok()) << world.status();
    world_ = std::make_unique<sim::World>(*std::move(world));
  }

  // The keyframe seen at `truth`, with exact odometry.
  absl::StatusOr<v1::KeyframeResult> Send(const Pose2& truth) {
    truth_.push_back(truth);
    const sim::Panorama panorama = sim::RenderPanorama(*world_, truth);
    v1::Keyframe keyframe;
    keyframe.set_map("lab");
    keyframe.set_robot_id("r1");
    keyframe.set_seq(static_cast<int64_t>(truth_.size()));
    keyframe.set_stamp(static_cast<double>(truth_.size()));
    *keyframe.mutable_odometry() = ToProto(truth);
    keyframe.set_image(testing::EncodePng(panorama.image));
    keyframe.set_panoramic(true);
    keyframe.mutable_depth()->Assign(panorama.depth.begin(), panorama.depth.end());
    return Submit(keyframe);
  }

  // Down the bottom corridor (y = 0, x = -6..6), then back 0.4 m to its
  // side, facing the other way, to x = 2; a restart; on back to x = -6.
  void DriveOutAndBackWithARestart() {
    Reopen();
    for (int x = -6; x <= 6; ++x) ASSERT_TRUE(Send({double(x), 0.0, 0.0}).ok());
    for (int x = 6; x >= 2; --x) ASSERT_TRUE(Send({double(x), 0.4, std::numbers::pi}).ok());
    nodes_before_restart_ = static_cast<int64_t>(truth_.size());
    Reopen();
    for (int x = 1; x >= -6; --x) ASSERT_TRUE(Send({double(x), 0.4, std::numbers::pi}).ok());
  }

  std::vector<ClosureRecord> AcceptedClosures() {
    std::vector<ClosureRecord> accepted;
    for (const ClosureRecord& c : Closures()) {
      if (c.state == ClosureState::kAccepted) accepted.push_back(c);
    }
    return accepted;
  }

  // T_matched_query in truth.
  Pose2 TrueRelative(const ClosureRecord& c) const {
    return Between(truth_[static_cast<size_t>(c.matched.value())],
                   truth_[static_cast<size_t>(c.query.value())]);
  }

  std::unique_ptr<sim::World> world_;
  std::vector<Pose2> truth_;  // By node id (one robot, no rejected keyframes).
  int64_t nodes_before_restart_ = 0;
};

TEST_F(MetricClosureTest, ClosuresCarryTheTrueRelativePoseAcrossARestart) {
  DriveOutAndBackWithARestart();
  const std::vector<ClosureRecord> closures = AcceptedClosures();
  int metric = 0, after_restart = 0;
  for (const ClosureRecord& c : closures) {
    SCOPED_TRACE(absl::StrFormat("closure %d: node %d -> %d, %s", c.id.value(), c.query.value(),
                                 c.matched.value(), c.evidence.method));
    if (c.evidence.method != PoseMethod::kPanoramaDepth) continue;
    ++metric;
    // A query after the restart matched a node from before it, whose depth
    // was decoded from SQLite.
    if (c.query.value() >= nodes_before_restart_) ++after_restart;
    const Pose2 truth = TrueRelative(c);
    EXPECT_NEAR(c.evidence.T_matched_query.x, truth.x, 0.05);
    EXPECT_NEAR(c.evidence.T_matched_query.y, truth.y, 0.05);
    EXPECT_NEAR(WrapAngle(c.evidence.T_matched_query.theta - truth.theta), 0.0, 0.02);
    // The registration's own covariance, centimetres, not the 0.5 m guess.
    EXPECT_LT(std::sqrt(c.evidence.covariance[0]), 0.1);
    EXPECT_GT(c.evidence.covariance[0], 0.0);
  }
  std::printf("%d of %zu accepted closures metric, %d made after the restart\n", metric,
              closures.size(), after_restart);
  EXPECT_GE(metric, 3) << closures.size() << " accepted closures";
  EXPECT_GE(after_restart, 2);
}

TEST_F(MetricClosureTest, WithoutMetricPosesTheClosureClaimsTheMatchedNode) {
  options_.engine.detection.metric_from_depth = false;
  DriveOutAndBackWithARestart();
  const std::vector<ClosureRecord> closures = AcceptedClosures();
  ASSERT_GE(closures.size(), 4u);
  for (const ClosureRecord& c : closures) {
    EXPECT_TRUE(c.evidence.method == PoseMethod::kPositionOnly ||
                c.evidence.method == PoseMethod::kPanoramaColumnShift)
        << PoseMethodText(c.evidence);
    EXPECT_EQ(c.evidence.T_matched_query.x, 0.0);
    EXPECT_EQ(c.evidence.T_matched_query.y, 0.0);
    // ... which the truth says is 0.4 m off (or more).
    EXPECT_GT(std::hypot(TrueRelative(c).x, TrueRelative(c).y), 0.3);
  }
}

}  // namespace
}  // namespace loopmap
