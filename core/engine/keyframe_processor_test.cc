#include "core/engine/keyframe_processor.h"

#include <array>
#include <cmath>
#include <numbers>

#include "core/appearance/laser/testing/synthetic_scans.h"
#include "core/engine/prepare_keyframe.h"
#include "core/graph/optimizer/se2_problem.h"
#include "core/graph/optimizer/testing/batch_optimum.h"
#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

// Drives a MapState through keyframes the way the server does: compute the
// edit, then apply it.
class Driver {
 public:
  absl::StatusOr<KeyframeEdit> Step(Pose2 odom, int place = -1, double true_heading = 0,
                                    std::optional<PositionPrior> prior = std::nullopt,
                                    std::vector<double> odometry_covariance = {}) {
    KeyframeInput input;
    input.position_prior = prior;
    input.odometry_covariance = std::move(odometry_covariance);
    input.map = "m";
    input.robot_id = "r";
    input.seq = ++seq_;
    input.T_odom_robot = odom;
    if (place >= 0) {
      const int shift = static_cast<int>(std::lround(true_heading * 320 / (2 * std::numbers::pi)));
      std::vector<uint8_t> png;
      cv::imencode(".png", testing::ShiftColumns(testing::SyntheticPanorama(1000 + place), shift),
                   png);
      input.image.assign(png.begin(), png.end());
      input.panoramic = true;
    }
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
    if (!prepared.ok()) return prepared.status();
    absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
    if (!computed.ok()) return computed.status();
    state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    return computed->edit;
  }

  EngineOptions options;
  MapState state{MapId(1), "m"};
  int64_t seq_ = 0;
};

// A robot's proposal of a loop to `matched` with a confident score.
ProposedLoop Proposal(int64_t matched, const Pose2& T_matched_query,
                      const std::array<double, 9>& covariance) {
  ProposedLoop loop;
  loop.matched_node = matched;
  loop.T_matched_query = T_matched_query;
  loop.covariance = covariance;
  loop.score = 0.9;
  return loop;
}

// The robot's odometry covariance replaces the model, per axis as the
// optimiser's information reads it: sigma_x = 0.2 m, sigma_y = 0.1 m gives
// 0.2 m (not sqrt(0.04 + 0.01) = 0.22 m), sigma_theta 0.05 rad, and its
// inverse is the edge's information.
TEST(KeyframeProcessorTest, StatedOdometryCovarianceSetsTheEdgeSigmasPerAxis) {
  Driver driver;
  ASSERT_TRUE(driver.Step({0, 0, 0}).ok());
  auto second = driver.Step({1, 0, 0}, -1, 0, std::nullopt, {0.04, 0, 0, 0, 0.01, 0, 0, 0, 0.0025});
  ASSERT_TRUE(second.ok()) << second.status();
  ASSERT_TRUE(second->odometry_edge.has_value());
  EXPECT_NEAR(second->odometry_edge->variance, 0.2, 1e-12);
  EXPECT_NEAR(second->odometry_edge->theta_sigma, 0.05, 1e-12);
  // The optimiser reads the whole covariance: its inverse.
  ASSERT_TRUE(second->odometry_edge->information.has_value());
  const std::array<double, 6>& information = *second->odometry_edge->information;
  EXPECT_NEAR(information[0], 25.0, 1e-9);
  EXPECT_NEAR(information[1], 0.0, 1e-9);
  EXPECT_NEAR(information[3], 100.0, 1e-9);
  EXPECT_NEAR(information[5], 400.0, 1e-9);
  // Smaller than the model's 6 % of the step: the robot's word stands.
  auto third = driver.Step({2, 0, 0}, -1, 0, std::nullopt, {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-6});
  ASSERT_TRUE(third.ok()) << third.status();
  EXPECT_NEAR(third->odometry_edge->variance, 0.01, 1e-12);
}

// A laser keyframe's odometry edge is the odometry fused with the scan
// registration against the previous node (scan_odometry.h): drifted wheel
// odometry moves most of the way to the true motion, the edge states the
// fused information, and the node is placed by it. Off, or against a robot's
// confident stated covariance, the odometry stands.
TEST(KeyframeProcessorTest, LaserKeyframesFuseTheirScanRegistrationIntoTheOdometryEdge) {
  const Pose2 a{0.0, 0.0, 0.1}, b{0.45, 0.2, 0.25};
  const Pose2 truth = Between(a, b);
  const Pose2 odometry_b = Compose(a, {truth.x + 0.04, truth.y - 0.03, truth.theta + 0.04});
  auto run = [&](bool enabled, std::vector<double> covariance) -> absl::StatusOr<KeyframeEdit> {
    EngineOptions options;
    options.scan_odometry.enabled = enabled;
    MapState state{MapId(1), "m"};
    absl::StatusOr<KeyframeEdit> last;
    int seq = 0;
    for (const auto& [odom, pose] : {std::pair{a, a}, std::pair{odometry_b, b}}) {
      KeyframeInput input;
      input.map = "m";
      input.robot_id = "r";
      input.seq = ++seq;
      input.T_odom_robot = odom;
      if (seq == 2) input.odometry_covariance = covariance;
      const testing::SyntheticScan scan =
          testing::RayCast(testing::IrregularRoom(), pose, 30.0, 0.01, seq);
      input.scan_ranges = scan.ranges;
      input.scan_angle_min = scan.angle_min;
      input.scan_angle_increment = scan.angle_increment;
      absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
      if (!prepared.ok()) return prepared.status();
      absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
      if (!computed.ok()) return computed.status();
      state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
      last = computed->edit;
    }
    return last;
  };
  auto error = [&](const KeyframeEdit& edit) {
    const Pose2 e = Between(truth, edit.odometry_edge->T_from_to);
    return std::hypot(e.x, e.y) + std::abs(e.theta);
  };
  const double odometry_error = 0.05 + 0.04;
  auto fused = run(true, {});
  ASSERT_TRUE(fused.ok()) << fused.status();
  ASSERT_TRUE(fused->odometry_edge && fused->odometry_edge->information);
  EXPECT_LT(error(*fused), 0.5 * odometry_error);
  EXPECT_GT((*fused->odometry_edge->information)[5], 1.0 / (0.03 * 0.03));  // Surer in heading.
  const Pose2 placed = fused->odometry_edge->T_from_to;  // The first node sits at the origin.
  EXPECT_NEAR(fused->node.T_world_node.x, placed.x, 1e-9);
  auto off = run(false, {});
  ASSERT_TRUE(off.ok()) << off.status();
  EXPECT_NEAR(error(*off), odometry_error, 0.01);
  EXPECT_FALSE(off->odometry_edge->information.has_value());
  auto stated = run(true, {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6});  // 1 mm, 1 mrad.
  ASSERT_TRUE(stated.ok()) << stated.status();
  EXPECT_NEAR(error(*stated), odometry_error, 0.01);
}

// Robots' frames are not merged on closures: each robot's first node is its
// own origin, so a closure into another robot's node (here an exact proposal
// the gate would pass, since both frames start at the same origin) is kept
// as a candidate with the reason and the graph does not take it.
TEST(KeyframeProcessorTest, AClosureIntoAnotherRobotsFrameIsHeldAsACandidate) {
  EngineOptions options;
  MapState state(MapId(1), "m");
  auto step = [&](const std::string& robot, int64_t seq, Pose2 odom,
                  std::optional<int64_t> loop_to) -> absl::StatusOr<KeyframeEdit> {
    KeyframeInput input;
    input.map = "m";
    input.robot_id = robot;
    input.seq = seq;
    input.stamp = static_cast<double>(seq);
    input.T_odom_robot = odom;
    if (loop_to) {
      input.proposed_loops.push_back(
          Proposal(*loop_to, {odom.x - 1.0, 0, 0}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001}));
    }
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
    if (!prepared.ok()) return prepared.status();
    absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
    if (!computed.ok()) return computed.status();
    state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    return computed->edit;
  };
  // Robot a out to x = 3 and back to x = 1, where it closes with its own
  // node 1 (the control: the same proposal within one frame is accepted).
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(step("a", k, {double(k), 0, 0}, std::nullopt).ok());
  absl::StatusOr<KeyframeEdit> own = step("a", 4, {1, 0, 0}, 1);
  ASSERT_TRUE(own.ok()) << own.status();
  ASSERT_TRUE(own->closure.has_value());
  EXPECT_EQ(own->closure->state, ClosureState::kAccepted);
  // Robot b, from its own origin, proposes the same loop into robot a's node.
  ASSERT_TRUE(step("b", 0, {0, 0, 0}, std::nullopt).ok());
  absl::StatusOr<KeyframeEdit> across = step("b", 1, {1, 0, 0}, 1);
  ASSERT_TRUE(across.ok()) << across.status();
  ASSERT_TRUE(across->closure.has_value());
  EXPECT_EQ(across->closure->state, ClosureState::kCandidate);
  EXPECT_EQ(across->closure->matched, NodeId(1));
  EXPECT_NE(across->closure->reason.find("robot \"a\"'s frame"), std::string::npos)
      << across->closure->reason;
  EXPECT_FALSE(across->loop_edge.has_value());
  EXPECT_TRUE(across->pose_updates.empty());
  bool audited = false;
  for (const CandidateAudit& audit : across->audit) {
    if (audit.closure != across->closure->id) continue;
    audited = true;
    EXPECT_EQ(audit.outcome, AuditOutcome::kRejected);
    EXPECT_NE(audit.reason.find("held as a candidate"), std::string::npos) << audit.reason;
  }
  EXPECT_TRUE(audited);
  EXPECT_EQ(state.closure(across->closure->id)->state, ClosureState::kCandidate);
}

// A keyframe whose robot proposes loops to several nodes closes all that pass
// the gate when the map allows it, each with its own closure and loop edge;
// while its closure is pending, only that one.
TEST(KeyframeProcessorTest, SeveralProposedLoopsCloseTogetherWhenAllowed) {
  for (const bool pending : {false, true}) {
    SCOPED_TRACE(pending ? "pending" : "accepted");
    EngineOptions options;
    options.proposed_loops.max_accepted_per_keyframe = 3;
    if (pending) options.validation.proposed_uncertain_below_score = 1.0;
    MapState state(MapId(1), "m");
    for (int k = 0; k < 6; ++k) {
      KeyframeInput input;
      input.map = "m";
      input.robot_id = "r";
      input.seq = k;
      input.stamp = k;
      // Out along x and back: keyframe 5 stands where keyframe 1 stood.
      input.T_odom_robot = {k <= 3 ? double(k) : 6.0 - k, 0.0, k <= 3 ? 0.0 : M_PI};
      if (k == 5) {
        for (int64_t matched : {1, 2}) {
          input.proposed_loops.push_back(
              Proposal(matched, {1.0 - matched, 0.0, M_PI}, {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001}));
        }
      }
      absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
      ASSERT_TRUE(prepared.ok()) << prepared.status();
      absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
      ASSERT_TRUE(computed.ok()) << computed.status();
      if (k == 5) {
        const KeyframeEdit& edit = computed->edit;
        ASSERT_TRUE(edit.closure.has_value());
        EXPECT_EQ(edit.closure->id, ClosureId(1));
        int accepted = 0, not_selected = 0;
        for (const CandidateAudit& audit : edit.audit) {
          accepted += audit.outcome == AuditOutcome::kAccepted ? 1 : 0;
          not_selected += audit.outcome == AuditOutcome::kNotSelected ? 1 : 0;
        }
        if (pending) {
          EXPECT_EQ(edit.closure->state, ClosureState::kPending);
          EXPECT_TRUE(edit.additional_loops.empty());
          EXPECT_EQ(not_selected, 1);
        } else {
          EXPECT_EQ(edit.closure->state, ClosureState::kAccepted);
          ASSERT_EQ(edit.additional_loops.size(), 1u);
          const AdditionalLoop& more = edit.additional_loops[0];
          EXPECT_EQ(more.closure.id, ClosureId(2));
          // Both proposals are exact: either may be the main one.
          EXPECT_EQ(edit.closure->matched.value() + more.closure.matched.value(), 3);
          EXPECT_NE(edit.closure->matched, more.closure.matched);
          EXPECT_EQ(more.edge.from, more.closure.matched);
          EXPECT_EQ(more.edge.to, NodeId(5));
          EXPECT_EQ(accepted, 2);
          EXPECT_NE(edit.version.cause.find("and 1 more loops"), std::string::npos)
              << edit.version.cause;
        }
      }
      state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    }
    EXPECT_EQ(state.closures().size(), pending ? 1u : 2u);
    EXPECT_EQ(state.graph().edges.size(), pending ? 6u : 7u);
  }
}

TEST(KeyframeProcessorTest, EveryKeyframeIsANewVersionWithAnOdometryEdge) {
  Driver driver;
  auto first = driver.Step({0, 0, 0});
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(first->odometry_edge.has_value());
  EXPECT_FALSE(first->version.parent.valid());
  auto second = driver.Step({1, 0, 0});
  ASSERT_TRUE(second.ok());
  ASSERT_TRUE(second->odometry_edge.has_value());
  EXPECT_EQ(second->odometry_edge->from, first->node.id);
  EXPECT_EQ(second->version.parent, first->version.id);
  EXPECT_NEAR(second->node.variance, 0.06, 1e-12);
}

TEST(KeyframeProcessorTest, ImpossibleOdometryJumpIsRefused) {
  Driver driver;
  ASSERT_TRUE(driver.Step({0, 0, 0}).ok());
  auto jump = driver.Step({5000, 0, 0});
  ASSERT_FALSE(jump.ok());
  EXPECT_NE(jump.status().message().find("jumps"), std::string::npos);
}

TEST(KeyframeProcessorTest, RecentNodesAreNotCandidates) {
  Driver driver;
  // The same place seen at every step for 5 m: all within the exclusion.
  for (int i = 0; i < 6; ++i) {
    auto edit = driver.Step({double(i), 0, 0}, /*place=*/7);
    ASSERT_TRUE(edit.ok()) << edit.status();
    EXPECT_TRUE(edit->audit.empty()) << "step " << i;
    EXPECT_FALSE(edit->closure.has_value());
  }
}

TEST(KeyframeProcessorTest, SamePlaceFarFromTheEstimateIsRejectedByTheGate) {
  Driver driver;
  ASSERT_TRUE(driver.Step({0, 0, 0}, 1).ok());
  for (int i = 1; i <= 20; ++i) ASSERT_TRUE(driver.Step({double(i), 0, 0}, 100 + i).ok());
  // Place 1 again, but 20 m from where it was seen: perceptual aliasing.
  auto edit = driver.Step({21, 0, 0}, 1);
  ASSERT_TRUE(edit.ok());
  EXPECT_FALSE(edit->closure.has_value());
  bool gated = false;
  for (const CandidateAudit& audit : edit->audit) {
    if (audit.candidate == NodeId(0)) {
      gated = audit.stage == AuditStage::kGate && audit.outcome == AuditOutcome::kRejected;
      EXPECT_EQ(audit.thresholds, EngineOptions().detection.Thresholds());
    }
  }
  EXPECT_TRUE(gated);
}

TEST(KeyframeProcessorTest, ClosureRecoversHeadingFromTheColumnShift) {
  Driver driver;
  // Out 6 m east, back west to the start: at the end the robot faces west
  // (heading pi) where it first faced east, so the panorama is shifted by half.
  ASSERT_TRUE(driver.Step({0, 0, 0}, 0, 0).ok());
  for (int i = 1; i <= 6; ++i) ASSERT_TRUE(driver.Step({double(i), 0, 0}, 10 + i, 0).ok());
  ASSERT_TRUE(driver.Step({6, 0, std::numbers::pi}, 17, std::numbers::pi).ok());
  for (int i = 5; i >= 1; --i) {
    ASSERT_TRUE(driver.Step({double(i), 0, std::numbers::pi}, 20 + i, std::numbers::pi).ok());
  }
  // Back at the start; odometry says 0.3 m off and heading 0.05 rad off.
  auto edit = driver.Step({0.3, 0, std::numbers::pi + 0.05}, 0, std::numbers::pi);
  ASSERT_TRUE(edit.ok()) << edit.status();
  ASSERT_TRUE(edit->closure.has_value());
  EXPECT_EQ(edit->closure->matched, NodeId(0));
  EXPECT_NEAR(std::abs(edit->closure->evidence.T_matched_query.theta), std::numbers::pi, 0.03);
  EXPECT_EQ(edit->closure->evidence.T_matched_query.x, 0.0);  // Position-only constraint.
  EXPECT_GT(edit->closure->evidence.covariance[0], 0.1);      // ... and it says so.
  ASSERT_TRUE(edit->loop_edge.has_value());
  EXPECT_FALSE(edit->pose_updates.empty());
}

// The same revisit as above, with an absolute position prior (e.g. GPS).
void DriveOutAndBack(Driver& driver) {
  ASSERT_TRUE(driver.Step({0, 0, 0}, 0, 0).ok());
  for (int i = 1; i <= 6; ++i) ASSERT_TRUE(driver.Step({double(i), 0, 0}, 10 + i, 0).ok());
  ASSERT_TRUE(driver.Step({6, 0, std::numbers::pi}, 17, std::numbers::pi).ok());
  for (int i = 5; i >= 1; --i) {
    ASSERT_TRUE(driver.Step({double(i), 0, std::numbers::pi}, 20 + i, std::numbers::pi).ok());
  }
}

TEST(KeyframeProcessorTest, PositionPriorRestrictsTheSearchToConsistentPlaces) {
  Driver near, far;
  DriveOutAndBack(near);
  DriveOutAndBack(far);
  auto consistent = near.Step({0.3, 0, std::numbers::pi + 0.05}, 0, std::numbers::pi,
                              PositionPrior{0.1, 0.0, 1.0});
  ASSERT_TRUE(consistent.ok());
  EXPECT_TRUE(consistent->closure.has_value());
  // A prior 40 m away: node 0 is not even a candidate.
  auto contradicted = far.Step({0.3, 0, std::numbers::pi + 0.05}, 0, std::numbers::pi,
                               PositionPrior{40.0, 0.0, 1.0});
  ASSERT_TRUE(contradicted.ok());
  EXPECT_FALSE(contradicted->closure.has_value());
  for (const CandidateAudit& audit : contradicted->audit) EXPECT_NE(audit.candidate, NodeId(0));
}

// The incremental backend's settling, cut short by its work bound at the
// closure, goes on at the keyframes after it that close nothing: their
// edits move poses and say so, and the map ends at the optimum of its graph.
// With resume_settling off they move nothing and the map stays off it.
TEST(KeyframeProcessorTest, AnInterruptedCorrectionGoesOnAtTheNextKeyframes) {
  for (const bool resume : {true, false}) {
    SCOPED_TRACE(resume ? "resume" : "no resume");
    EngineOptions options;
    options.backend = GraphBackend::kIncremental;
    options.incremental.max_settle_updates = 1;
    options.incremental.resume_settling = resume;
    MapState state(MapId(1), "m");
    // A lap of 40 1-m steps whose odometry turns 0.012 rad per step too far,
    // closed at keyframe 40 by a proposed loop to keyframe 0, then 10 steps on.
    const int lap = 40;
    const double turn = 2 * std::numbers::pi / lap;
    Pose2 odom{0, 0, 0};
    int resumed = 0;
    for (int k = 0; k <= lap + 10; ++k) {
      if (k > 0) odom = Compose(odom, {1.0, 0.0, turn + 0.012});
      KeyframeInput input;
      input.map = "m";
      input.robot_id = "r";
      input.seq = k;
      input.stamp = k;
      input.T_odom_robot = odom;
      if (k == lap) {
        input.proposed_loops.push_back(
            Proposal(0, {0.0, 0.0, 0.0}, {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-5}));
      }
      absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
      ASSERT_TRUE(prepared.ok()) << prepared.status();
      absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
      ASSERT_TRUE(computed.ok()) << computed.status();
      const KeyframeEdit& edit = computed->edit;
      if (k == lap) {
        ASSERT_TRUE(edit.closure.has_value()) << edit.version.cause;
        ASSERT_EQ(edit.closure->state, ClosureState::kAccepted) << edit.closure->reason;
      } else if (k > lap && !edit.pose_updates.empty()) {
        ++resumed;
        EXPECT_NE(edit.version.cause.find("correction resumed by incremental"), std::string::npos)
            << edit.version.cause;
      }
      state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    }
    std::vector<Pose2> poses;
    for (const GraphNode& node : state.graph().nodes) poses.push_back(node.T_world_node);
    const double rmse = PositionRmse(poses, testing::BatchOptimum(state.graph()));
    if (resume) {
      EXPECT_GT(resumed, 0);
      EXPECT_LT(rmse, 1e-3);
    } else {
      EXPECT_EQ(resumed, 0);
      EXPECT_GT(rmse, 5e-3);
    }
  }
}

}  // namespace
}  // namespace loopmap
