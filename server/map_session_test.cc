#include "server/map_session.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <numbers>

#include "core/appearance/laser/testing/synthetic_scans.h"
#include "core/engine/prepare_keyframe.h"
#include "gtest/gtest.h"
#include "server/testing/test_images.h"
#include "storage/memory/memory_map_store.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

class MapSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto map = store_.CreateMap("lab", "");
    ASSERT_TRUE(map.ok()) << map.status();
    map_ = *map;
    Reopen();
  }

  void Reopen() {
    session_.reset();
    auto session = MapSession::Open(&store_, map_, options_, &clock_);
    ASSERT_TRUE(session.ok()) << session.status();
    session_ = *std::move(session);
  }

  KeyframeInput Input(int64_t seq, Pose2 odom, std::string image = "") {
    KeyframeInput input;
    input.map = "lab";
    input.robot_id = "r1";
    input.seq = seq;
    input.stamp = static_cast<double>(seq);
    input.T_odom_robot = odom;
    input.image = std::move(image);
    input.panoramic = !input.image.empty();
    return input;
  }

  absl::StatusOr<v1::KeyframeResult> Send(KeyframeInput input) {
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options_.engine);
    if (!prepared.ok()) return prepared.status();
    std::promise<absl::StatusOr<v1::KeyframeResult>> promise;
    session_->Submit(
        *std::move(prepared), "input-bytes",
        [&](absl::StatusOr<v1::KeyframeResult> r) { promise.set_value(std::move(r)); });
    return promise.get_future().get();
  }

  MemoryMapStore store_;
  MapRecord map_;
  MapSessionOptions options_;
  FakeClock clock_{1'000'000};
  std::unique_ptr<MapSession> session_;
};

TEST_F(MapSessionTest, FirstNodeAtOriginThenOdometryAndVarianceGrow) {
  auto first = Send(Input(1, {5, 5, 1}));
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->node_id(), 0);
  EXPECT_EQ(first->pose().x(), 0);
  EXPECT_EQ(first->pose().theta(), 0);
  EXPECT_EQ(first->variance(), 0);
  // The robot drives 2 m along its own x axis (odometry heading 1 rad).
  auto second = Send(Input(2, {5 + 2 * std::cos(1.0), 5 + 2 * std::sin(1.0), 1}));
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_NEAR(second->pose().x(), 2.0, 1e-9);
  EXPECT_NEAR(second->pose().y(), 0.0, 1e-9);
  EXPECT_NEAR(second->variance(), 0.12, 1e-9);
  EXPECT_EQ(second->acked_seq(), 2);
  EXPECT_GT(second->map_version(), first->map_version());
}

TEST_F(MapSessionTest, AckedKeyframesAreInTheStoreAndSurviveReopen) {
  for (int i = 1; i <= 5; ++i) ASSERT_TRUE(Send(Input(i, {double(i), 0, 0})).ok());
  Reopen();
  auto loaded = store_.LoadMap(map_.id);
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->nodes.size(), 5u);
  auto next = Send(Input(6, {6, 0, 0}));
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_EQ(next->node_id(), 5);
  EXPECT_NEAR(next->pose().x(), 5.0, 1e-9);  // Odometry chain resumed after reopen.
}

TEST_F(MapSessionTest, DuplicateSeqGetsTheSameAckAndStoresNothing) {
  auto first = Send(Input(1, {0, 0, 0}));
  auto second = Send(Input(2, {1, 0, 0}));
  ASSERT_TRUE(second.ok());
  auto again = Send(Input(2, {1, 0, 0}));
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->duplicate());
  EXPECT_EQ(again->node_id(), second->node_id());
  EXPECT_EQ(again->map_version(), second->map_version());
  EXPECT_EQ(store_.LoadMap(map_.id)->nodes.size(), 2u);
}

TEST_F(MapSessionTest, OutOfOrderSeqIsRefusedAndStoresNothing) {
  ASSERT_TRUE(Send(Input(5, {0, 0, 0})).ok());
  ASSERT_TRUE(Send(Input(9, {1, 0, 0})).ok());
  auto late = Send(Input(7, {2, 0, 0}));
  ASSERT_FALSE(late.ok());
  EXPECT_EQ(late.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(late.status().message().find("seq"), std::string::npos) << late.status();
  EXPECT_EQ(store_.LoadMap(map_.id)->nodes.size(), 2u);
}

TEST_F(MapSessionTest, FailedCommitLatchesTheMapAndAcksNothing) {
  ASSERT_TRUE(Send(Input(1, {0, 0, 0})).ok());
  store_.FailCommitAfter(0);
  auto failed = Send(Input(2, {1, 0, 0}));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().code(), absl::StatusCode::kUnavailable);
  store_.ClearCommitFailure();
  // Still latched: the in-memory state may be ahead of the disk.
  auto after = Send(Input(3, {2, 0, 0}));
  EXPECT_EQ(after.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(session_->summary().latched);
  EXPECT_EQ(store_.LoadMap(map_.id)->nodes.size(), 1u);
}

TEST_F(MapSessionTest, AcksCarryTheNavigationTargetAndThePlannerSurvivesReopen) {
  std::vector<v1::KeyframeResult> acks;
  for (int i = 0; i <= 9; ++i) {
    KeyframeInput input = Input(i + 1, {double(i), 0, 0});
    input.frontier_headings = {0.0, std::numbers::pi};
    auto ack = Send(input);
    ASSERT_TRUE(ack.ok()) << ack.status();
    acks.push_back(*ack);
  }
  EXPECT_EQ(acks[5].navigation().mode(), v1::NAVIGATION_MODE_PURE_EXPLORATION);
  EXPECT_TRUE(acks[5].navigation().has_heading());
  EXPECT_EQ(acks[5].navigation().heading(), 0.0);  // Least turn, unexplored.
  const v1::NavigationTarget& last = acks.back().navigation();
  EXPECT_EQ(last.mode(), v1::NAVIGATION_MODE_LOOP_CLOSING);  // D_F 9 m > D_I 7 m.
  ASSERT_TRUE(last.has_target());
  EXPECT_EQ(last.target_node(), 0);
  EXPECT_NEAR(last.distance_since_closure_m(), 9.0, 1e-9);
  auto asked = session_->navigation("r1");
  ASSERT_TRUE(asked.ok());
  EXPECT_EQ(asked->target_node(), 0);
  EXPECT_EQ(session_->navigation("nobody").status().code(), absl::StatusCode::kNotFound);
  // The planner is stored as its own record beside each ack, with what the
  // ack does not say (how far the robot went since the target was chosen).
  for (int64_t seq : {6, 10}) {
    auto journal = store_.FindJournal(map_.id, "r1", seq);
    ASSERT_TRUE(journal.ok() && journal->has_value()) << journal.status();
    ASSERT_TRUE((*journal)->planner.has_value()) << seq;
  }
  const PlannerState stored = *(*store_.FindJournal(map_.id, "r1", 10))->planner;
  EXPECT_EQ(stored.mode, PlannerMode::kLoopClosing);
  EXPECT_NEAR(stored.distance_since_closure_m, 9.0, 1e-9);
  EXPECT_EQ(stored.target, NodeId(0));
  EXPECT_GT(stored.since_target_chosen_m, 0.0);

  Reopen();
  auto restored = session_->navigation("r1");
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_EQ(restored->mode(), v1::NAVIGATION_MODE_LOOP_CLOSING);
  auto next = Send(Input(11, {10, 0, 0}));
  ASSERT_TRUE(next.ok());
  EXPECT_NEAR(next->navigation().distance_since_closure_m(), 10.0, 1e-9);  // Resumed, not reset.
}

// Real camera images (RTAB-Map samples): a 4 x 4 m square of places 1..16,
// then back at the start the robot sees image 41, a true revisit of image 1.
TEST_F(MapSessionTest, CameraRevisitClosesThroughTheBagOfWordsOnRealData) {
  const absl::StatusOr<std::filesystem::path> image_41 =
      testing::RealDataPath("images/rtabmap-samples-lcd/images/41.jpg");
  ASSERT_TRUE(image_41.ok()) << image_41.status();
  const std::filesystem::path dir = image_41->parent_path();
  // The detector alone: no validation (the 0.4 m of drift would make the
  // closure pending, and this log cannot be sent to look again).
  options_.engine.validation.uncertain_below_inliers = 0;
  options_.engine.validation.doubtful_correction_m = 0;
  Reopen();
  auto read = [&](int k) {
    std::ifstream in(dir / (std::to_string(k) + ".jpg"), std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  Pose2 odom;
  absl::StatusOr<v1::KeyframeResult> ack;
  for (int step = 0; step <= 16; ++step) {
    KeyframeInput input = Input(step + 1, odom, read(step == 16 ? 41 : step + 1));
    input.panoramic = false;
    ack = Send(input);
    ASSERT_TRUE(ack.ok()) << ack.status();
    const bool corner = (step + 1) % 4 == 0;
    odom = Compose(odom, {1.0, 0.0, (corner ? std::numbers::pi / 2 : 0.0) + 0.01});
  }
  ASSERT_EQ(ack->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << ack->DebugString();
  // Image 41 revisits images 1-3 (nodes 0-2) by the dataset's ground truth.
  EXPECT_LE(ack->closure().matched_node(), 2);
  auto closures = store_.ListClosures(map_.id);
  ASSERT_EQ(closures->size(), 1u);
  EXPECT_EQ((*closures)[0].detector, ClosureDetector::kBow);
  // The vocabulary is rebuilt from the stored features after a restart.
  Reopen();
  KeyframeInput again = Input(18, odom, read(41));
  again.panoramic = false;
  auto revisit = Send(again);
  ASSERT_TRUE(revisit.ok()) << revisit.status();
  EXPECT_EQ(revisit->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << revisit->DebugString();
}

ProposedLoop Proposal(int64_t node, Pose2 T_matched_query) {
  ProposedLoop loop;
  loop.matched_node = node;
  loop.T_matched_query = T_matched_query;
  loop.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001};
  loop.source = "scan_matcher";
  return loop;
}

// A robot drives a 3 x 3 m square (odometry drifting) and, back at the start,
// proposes a loop to node 0 from its own scan matcher.
TEST_F(MapSessionTest, ConsistentRobotProposalClosesTheLoop) {
  Pose2 odom;
  for (int step = 0; step < 12; ++step) {
    ASSERT_TRUE(Send(Input(step + 1, odom)).ok());
    const bool corner = (step + 1) % 3 == 0;
    odom = Compose(odom, {1.0, 0.0, (corner ? std::numbers::pi / 2 : 0.0) + 0.02});
  }
  KeyframeInput back = Input(13, odom);
  back.proposed_loops.push_back(Proposal(0, {0.0, 0.0, 0.0}));
  auto result = Send(back);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << result->DebugString();
  EXPECT_EQ(result->closure().matched_node(), 0);
  EXPECT_LT(std::hypot(result->pose().x(), result->pose().y()), 0.1);
  auto closures = store_.ListClosures(map_.id);
  ASSERT_EQ(closures->size(), 1u);
  EXPECT_EQ((*closures)[0].detector, ClosureDetector::kProposed);
  EXPECT_EQ(ClosureDetectorText((*closures)[0]), "proposed/scan_matcher");
}

TEST_F(MapSessionTest, AClosureTheSolvedGraphDisagreesWithIsQuarantined) {
  // Any residual at all counts as disagreement here, to see the mechanism.
  options_.engine.quarantine.max_loop_chi2 = 1e-12;
  Reopen();
  Pose2 odom;
  for (int step = 0; step < 12; ++step) {
    ASSERT_TRUE(Send(Input(step + 1, odom)).ok());
    const bool corner = (step + 1) % 3 == 0;
    odom = Compose(odom, {1.0, 0.0, (corner ? std::numbers::pi / 2 : 0.0) + 0.02});
  }
  KeyframeInput back = Input(13, odom);
  back.proposed_loops.push_back(Proposal(0, {0.0, 0.0, 0.0}));
  auto result = Send(back);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->loop_outcome(), v1::LOOP_OUTCOME_CANDIDATES_REJECTED) << result->DebugString();
  // Placed by odometry alone, about 0.5 m from the start.
  EXPECT_GT(std::hypot(result->pose().x(), result->pose().y()), 0.2);
  auto closures = store_.ListClosures(map_.id);
  ASSERT_EQ(closures->size(), 1u);
  EXPECT_EQ((*closures)[0].state, ClosureState::kRejected);
  EXPECT_NE((*closures)[0].reason.find("quarantined after the solve: loop residual chi2"),
            std::string::npos)
      << (*closures)[0].reason;
  auto detail = store_.GetClosure(map_.id, (*closures)[0].id);
  ASSERT_TRUE(detail.ok());
  bool audited = false;
  for (const CandidateAudit& audit : detail->audit) {
    audited |= audit.stage == AuditStage::kBackend && audit.outcome == AuditOutcome::kRejected;
  }
  EXPECT_TRUE(audited);
  // The loop left the graph: only odometry edges.
  GraphPageRequest request;
  auto page = store_.ReadGraph(map_.id, request);
  ASSERT_TRUE(page.ok());
  for (const StoredEdge& edge : page->edges) EXPECT_EQ(edge.edge.kind, EdgeKind::kOdometry);
}

TEST_F(MapSessionTest, ProposalToAnUnknownNodeIsRefusedAndStoresNothing) {
  ASSERT_TRUE(Send(Input(1, {0, 0, 0})).ok());
  KeyframeInput bad = Input(2, {1, 0, 0});
  bad.proposed_loops.push_back(Proposal(77, {}));
  auto result = Send(bad);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(result.status().message().find("proposed_loops[0]"), std::string::npos);
  EXPECT_EQ(store_.LoadMap(map_.id)->nodes.size(), 1u);
}

// Laser keyframes round a room (26 m) with a heading bias in odometry; the
// last scan is taken where the first was. Returns the true poses.
std::vector<Pose2> RoomLoop() {
  std::vector<Pose2> truth;
  auto leg = [&](Pose2 from, Pose2 to, int steps) {
    for (int i = 0; i < steps; ++i) {
      const double a = static_cast<double>(i) / steps;
      truth.push_back({from.x + a * (to.x - from.x), from.y + a * (to.y - from.y), from.theta});
    }
  };
  const double half_pi = std::numbers::pi / 2;
  leg({-3, -2, 0}, {7, -2, 0}, 10);
  leg({7, -2, half_pi}, {7, 1, half_pi}, 3);
  leg({7, 1, 2 * half_pi}, {-3, 1, 2 * half_pi}, 10);
  leg({-3, 1, -half_pi}, {-3, -2, -half_pi}, 3);
  truth.push_back({-3, -2, 0});
  return truth;
}

KeyframeInput ScanInput(int64_t seq, const Pose2& truth, const Pose2& odom) {
  KeyframeInput input;
  input.map = "lab";
  input.robot_id = "r1";
  input.seq = seq;
  input.stamp = static_cast<double>(seq);
  input.T_odom_robot = odom;
  const testing::SyntheticScan scan =
      testing::RayCast(testing::IrregularRoom(), truth, 30.0, 0.005, static_cast<uint32_t>(seq));
  input.scan_angle_min = scan.angle_min;
  input.scan_angle_increment = scan.angle_increment;
  input.scan_ranges = scan.ranges;
  return input;
}

TEST_F(MapSessionTest, LaserRevisitClosesWithTheRegisteredRelativePoseAndSurvivesReopen) {
  const std::vector<Pose2> truth = RoomLoop();
  // Odometry: true motion with a 0.01 rad/m heading bias.
  Pose2 odom = truth[0];
  std::vector<Pose2> odometry = {odom};
  for (size_t i = 1; i < truth.size(); ++i) {
    Pose2 motion = Between(truth[i - 1], truth[i]);
    motion.theta += 0.01 * std::hypot(motion.x, motion.y);
    odom = Compose(odom, motion);
    odometry.push_back(odom);
  }
  absl::StatusOr<v1::KeyframeResult> last;
  for (size_t i = 0; i < truth.size(); ++i) {
    last = Send(ScanInput(static_cast<int64_t>(i + 1), truth[i], odometry[i]));
    ASSERT_TRUE(last.ok()) << last.status();
  }
  ASSERT_EQ(last->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << last->DebugString();
  EXPECT_EQ(last->closure().matched_node(), 0);
  // The registration, not a placeholder: near the true relative pose (identity).
  EXPECT_LT(std::hypot(last->closure().relative_pose().x(), last->closure().relative_pose().y()),
            0.05);
  // Every closure (the detector may close more than the last keyframe) is a
  // registration that agrees with the truth.
  auto closures = store_.ListClosures(map_.id);
  ASSERT_GE(closures->size(), 1u);
  for (const ClosureRecord& closure : *closures) {
    EXPECT_EQ(closure.detector, ClosureDetector::kLaser);
    EXPECT_GT(closure.evidence.covariance[0], 0.0);
    const Pose2 true_relative = Between(truth[static_cast<size_t>(closure.matched.value())],
                                        truth[static_cast<size_t>(closure.query.value())]);
    const Pose2& registered = closure.evidence.T_matched_query;
    EXPECT_LT(std::hypot(registered.x - true_relative.x, registered.y - true_relative.y), 0.1)
        << "closure " << closure.id.value() << ": node " << closure.query.value() << " ~ node "
        << closure.matched.value();
    EXPECT_LT(std::abs(WrapAngle(registered.theta - true_relative.theta)), 0.05);
  }

  // After a restart the scans are re-indexed from storage: driving on past
  // the start revisits node 1.
  Reopen();
  const Pose2 again = {-2, -2, 0};
  auto revisit = Send(ScanInput(static_cast<int64_t>(truth.size() + 1), again,
                                Compose(odometry.back(), Between(truth.back(), again))));
  ASSERT_TRUE(revisit.ok()) << revisit.status();
  EXPECT_EQ(revisit->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << revisit->DebugString();
  EXPECT_EQ(revisit->closure().matched_node(), 1);
}

// With laser_doubtful_correction_m set, a laser closure that moves the robot
// farther is pending until the next keyframes' registrations agree: driving
// on past the start, they match the first pass where the closure put the
// robot, and it is accepted by the validator.
TEST_F(MapSessionTest, ADoubtfulLaserClosureIsPendingUntilTheNextScansAgree) {
  options_.engine.validation.laser_doubtful_correction_m = 0.05;
  Reopen();
  std::vector<Pose2> truth = RoomLoop();
  for (const Pose2& on : {Pose2{-2.5, -2, 0}, Pose2{-2, -2, 0}, Pose2{-1.5, -2, 0}}) {
    truth.push_back(on);
  }
  // Odometry 8 % long: the loop comes back ~1 m off.
  Pose2 odom = truth[0];
  std::vector<Pose2> odometry = {odom};
  for (size_t i = 1; i < truth.size(); ++i) {
    Pose2 motion = Between(truth[i - 1], truth[i]);
    motion.x *= 1.08;
    motion.y *= 1.08;
    odom = Compose(odom, motion);
    odometry.push_back(odom);
  }
  std::optional<int64_t> pending;
  for (size_t i = 0; i < truth.size(); ++i) {
    absl::StatusOr<v1::KeyframeResult> ack =
        Send(ScanInput(static_cast<int64_t>(i + 1), truth[i], odometry[i]));
    ASSERT_TRUE(ack.ok()) << ack.status();
    if (!pending && ack->loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING) {
      pending = ack->closure().closure_id();
    }
  }
  ASSERT_TRUE(pending.has_value()) << "no laser closure was held";
  absl::StatusOr<std::vector<ClosureRecord>> closures = store_.ListClosures(map_.id);
  ASSERT_TRUE(closures.ok());
  bool found = false;
  for (const ClosureRecord& closure : *closures) {
    if (closure.id.value() != *pending) continue;
    found = true;
    EXPECT_EQ(closure.state, ClosureState::kAccepted) << closure.reason;
    EXPECT_NE(closure.reason.find("validated at attempt"), std::string::npos) << closure.reason;
  }
  EXPECT_TRUE(found);
}

// A 4 x 4 m square driven with a slight heading bias; on returning to the
// start the robot sees the first place again and the loop is closed, by
// either backend.
class MapSessionBackendTest : public MapSessionTest,
                              public ::testing::WithParamInterface<GraphBackend> {
 protected:
  void SetUp() override {
    options_.engine.backend = GetParam();
    MapSessionTest::SetUp();
  }
};

INSTANTIATE_TEST_SUITE_P(Backends, MapSessionBackendTest,
                         ::testing::Values(GraphBackend::kBatch, GraphBackend::kIncremental,
                                           GraphBackend::kRelaxation));

TEST_P(MapSessionBackendTest, RevisitingAPlaceClosesTheLoopAndCorrectsTheGraph) {
  Pose2 truth;
  Pose2 odom;
  int64_t seq = 0;
  std::vector<v1::KeyframeResult> results;
  for (int step = 0; step <= 16; ++step) {
    const uint32_t place = static_cast<uint32_t>(step % 16);
    const int shift = static_cast<int>(std::lround(truth.theta * 320 / (2 * std::numbers::pi)));
    auto result = Send(Input(
        ++seq, odom, testing::EncodePng(testing::ShiftColumns(testing::PlaceImage(place), shift))));
    ASSERT_TRUE(result.ok()) << result.status();
    results.push_back(*result);
    const bool corner = (step + 1) % 4 == 0;
    const Pose2 motion = {1.0, 0.0, corner ? std::numbers::pi / 2 : 0.0};
    truth = Compose(truth, motion);
    odom = Compose(odom, {1.0, 0.0, motion.theta + 0.01});  // 0.01 rad/m bias.
  }
  const v1::KeyframeResult& last = results.back();
  ASSERT_EQ(last.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << last.DebugString();
  EXPECT_EQ(last.closure().matched_node(), 0);
  // Without the closure, odometry puts the last node about 0.4 m off; after
  // relaxation it sits near the start.
  EXPECT_LT(std::hypot(last.pose().x(), last.pose().y()), 0.2);
  auto closures = store_.ListClosures(map_.id);
  ASSERT_TRUE(closures.ok());
  ASSERT_EQ(closures->size(), 1u);
  auto detail = store_.GetClosure(map_.id, (*closures)[0].id);
  ASSERT_TRUE(detail.ok());
  EXPECT_FALSE(detail->audit.empty());
}

}  // namespace
}  // namespace loopmap

namespace loopmap {
namespace {

// The probabilistic framework on the same 4 x 4 m square: one revisit of
// the start is not yet belief enough, a few consistent ones are, and the
// believed node then passes the same validations.
TEST_F(MapSessionTest, TheBayesFrameworkClosesAfterConsistentRevisits) {
  options_.engine.framework = LoopFramework::kBayes;
  Reopen();
  Pose2 truth;
  Pose2 odom;
  int64_t seq = 0;
  std::vector<v1::KeyframeResult> results;
  for (int step = 0; step <= 20; ++step) {
    const uint32_t place = static_cast<uint32_t>(step % 16);
    const int shift = static_cast<int>(std::lround(truth.theta * 320 / (2 * std::numbers::pi)));
    auto result = Send(Input(
        ++seq, odom, testing::EncodePng(testing::ShiftColumns(testing::PlaceImage(place), shift))));
    ASSERT_TRUE(result.ok()) << result.status();
    results.push_back(*result);
    const bool corner = (step + 1) % 4 == 0;
    const Pose2 motion = {1.0, 0.0, corner ? std::numbers::pi / 2 : 0.0};
    truth = Compose(truth, motion);
    odom = Compose(odom, {1.0, 0.0, motion.theta + 0.01});
  }
  // Nothing before the revisits, nothing at the first one.
  for (int step = 0; step <= 16; ++step) {
    EXPECT_NE(results[step].loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << step;
  }
  int closed = 0;
  for (int step = 17; step <= 20; ++step) {
    if (results[step].loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_ACCEPTED ||
        results[step].loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING) {
      ++closed;
      EXPECT_EQ(results[step].closure().matched_node(), step - 16) << step;
    }
  }
  EXPECT_GE(closed, 1);
  auto closures = store_.ListClosures(map_.id);
  ASSERT_TRUE(closures.ok());
  ASSERT_FALSE(closures->empty());
  auto detail = store_.GetClosure(map_.id, (*closures)[0].id);
  ASSERT_TRUE(detail.ok());
  bool believed = false;
  for (const CandidateAudit& audit : detail->audit) {
    believed |= audit.stage == AuditStage::kBayes && audit.outcome == AuditOutcome::kProposed;
  }
  EXPECT_TRUE(believed);
}

}  // namespace
}  // namespace loopmap
