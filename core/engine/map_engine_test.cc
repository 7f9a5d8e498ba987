// MapEngine against a history kept in memory (the store's part played by a
// fake that records what each outcome would have persisted): new inputs,
// and an operator rollback of an accepted closure, for real and as a dry run.
#include "core/engine/map_engine.h"

#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/engine/prepare_keyframe.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// What a store would hold, written from each outcome.
class FakeHistory final : public MapHistory {
 public:
  void Record(const MapState& state, const PreparedKeyframe& input, const KeyframeOutcome& step) {
    inputs_[{input.input.robot_id, input.input.seq}] = input;
    planners_[{input.input.robot_id, input.input.seq}] = step.navigation.state;
    parents_[step.edit.version.id.value()] = step.edit.version.parent;
    std::vector<NodeRecord>& nodes = nodes_[step.edit.version.id.value()];
    for (size_t i = 0; i < state.node_count(); ++i) {
      NodeRecord node = state.node(NodeId(static_cast<int64_t>(i)));
      node.T_world_node = state.graph().nodes[i].T_world_node;
      node.variance = state.graph().nodes[i].variance;
      nodes.push_back(node);
    }
    edges_[step.edit.version.id.value()] = state.graph().edges.size();
  }

  absl::StatusOr<PreparedKeyframe> JournaledInput(const NodeRecord& node) override {
    ++inputs_read;
    auto it = inputs_.find({node.robot_id, node.seq});
    if (it == inputs_.end()) return absl::DataLossError("no journaled input");
    return it->second;
  }
  absl::StatusOr<std::vector<NodeRecord>> NodesAt(VersionId version,
                                                  size_t* edge_count) override {
    auto it = nodes_.find(version.value());
    if (it == nodes_.end()) return absl::NotFoundError("no such version");
    *edge_count = edges_.at(version.value());
    return it->second;
  }
  absl::StatusOr<PlannerState> PlannerAfter(const std::string& robot_id, int64_t seq) override {
    auto it = planners_.find({robot_id, seq});
    if (it == planners_.end()) return absl::DataLossError("no ack");
    return it->second;
  }
  absl::StatusOr<VersionId> ParentOf(VersionId version) override {
    auto it = parents_.find(version.value());
    if (it == parents_.end()) return absl::NotFoundError("no such version");
    return it->second;
  }

  // The journal's inputs are gone; versions and nodes remain.
  void ForgetInputs() { inputs_.clear(); }

  int inputs_read = 0;

 private:
  std::map<std::pair<std::string, int64_t>, PreparedKeyframe> inputs_;
  std::map<std::pair<std::string, int64_t>, PlannerState> planners_;
  std::map<int64_t, VersionId> parents_;
  std::map<int64_t, std::vector<NodeRecord>> nodes_;
  std::map<int64_t, size_t> edges_;
};

// Out along x and back with a heading bias in the odometry; keyframe 5 stands
// where keyframe 1 stood and, with `propose`, the robot proposes that loop
// (the truth: a half turn, one metre back). Eight keyframes.
std::vector<KeyframeInput> OutAndBack(bool propose) {
  std::vector<KeyframeInput> inputs;
  for (int k = 0; k < 8; ++k) {
    KeyframeInput input;
    input.map = "m";
    input.robot_id = "r";
    input.seq = k;
    input.stamp = k;
    const double x = k <= 3 ? double(k) : 6.0 - k;
    input.T_odom_robot = {x, 0.02 * k, (k <= 3 ? 0.0 : std::numbers::pi) + 0.01 * k};
    if (propose && k == 5) {
      ProposedLoop loop;
      loop.matched_node = 1;
      loop.T_matched_query = {0.0, 0.0, std::numbers::pi};
      loop.covariance = {0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.001};
      loop.score = 0.9;
      input.proposed_loops.push_back(loop);
    }
    inputs.push_back(input);
  }
  return inputs;
}

struct EngineRun {
  std::unique_ptr<MapEngine> engine;
  FakeHistory history;
};

void Feed(EngineRun& run, const std::vector<KeyframeInput>& inputs) {
  for (const KeyframeInput& input : inputs) {
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, run.engine->options());
    ASSERT_TRUE(prepared.ok()) << prepared.status();
    const PreparedKeyframe kept = *prepared;
    absl::StatusOr<InputOutcome> outcome = run.engine->Process(*prepared, 0, run.history);
    ASSERT_TRUE(outcome.ok()) << outcome.status();
    ASSERT_FALSE(outcome->restoration.has_value());
    ASSERT_EQ(outcome->steps.size(), 1u);
    EXPECT_EQ(outcome->steps[0].seq, input.seq);
    EXPECT_TRUE(outcome->steps[0].trigger);
    run.history.Record(run.engine->state(), kept, outcome->steps[0].outcome);
  }
}

std::unique_ptr<EngineRun> Start(const std::vector<KeyframeInput>& inputs) {
  auto run = std::make_unique<EngineRun>();
  run->engine = std::make_unique<MapEngine>(std::make_unique<MapState>(MapId(1), "m"),
                                            EngineOptions{});
  Feed(*run, inputs);
  return run;
}

std::vector<std::array<double, 4>> Poses(const MapState& state) {
  std::vector<std::array<double, 4>> poses;
  for (const GraphNode& node : state.graph().nodes) {
    poses.push_back({node.T_world_node.x, node.T_world_node.y, node.T_world_node.theta,
                     node.variance});
  }
  return poses;
}

TEST(MapEngineTest, EachInputIsOneAppliedStepWithItsNodesPoseAndNavigation) {
  std::unique_ptr<EngineRun> run = Start(OutAndBack(true));
  const MapState& state = run->engine->state();
  ASSERT_EQ(state.node_count(), 8u);
  ASSERT_EQ(state.closures().size(), 1u);
  EXPECT_EQ(state.closures()[0].state, ClosureState::kAccepted);
  EXPECT_EQ(state.closures()[0].matched, NodeId(1));
  // The closure pulled keyframe 5 onto keyframe 1: odometry left them 8 cm
  // apart.
  const Pose2& one = state.graph().nodes[1].T_world_node;
  const Pose2& five = state.graph().nodes[5].T_world_node;
  EXPECT_LT(std::hypot(five.x - one.x, five.y - one.y), 0.04);
  EXPECT_EQ(run->history.inputs_read, 0);
}

TEST(MapEngineTest, RollbackOfAnAcceptedClosureReplaysAsIfItWasNeverProposed) {
  std::unique_ptr<EngineRun> run = Start(OutAndBack(true));
  std::unique_ptr<EngineRun> never = Start(OutAndBack(false));
  const auto before = Poses(run->engine->state());
  const ClosureId closure = run->engine->state().closures()[0].id;

  absl::StatusOr<RollbackOutcome> dry =
      run->engine->Rollback(closure, "operator:ana", "looks wrong", true, 5, run->history);
  ASSERT_TRUE(dry.ok()) << dry.status();
  EXPECT_EQ(Poses(run->engine->state()), before) << "a dry run changes nothing";
  EXPECT_EQ(run->engine->state().closures()[0].state, ClosureState::kAccepted);

  absl::StatusOr<RollbackOutcome> real =
      run->engine->Rollback(closure, "operator:ana", "looks wrong", false, 5, run->history);
  ASSERT_TRUE(real.ok()) << real.status();
  const RestorationRecord& record = real->restoration.record;
  EXPECT_EQ(record.closure, closure);
  EXPECT_EQ(record.forced_seq, 5);
  EXPECT_EQ(record.replayed_inputs, 3);  // Keyframes 5, 6 and 7.
  ASSERT_EQ(real->restoration.steps.size(), 3u);
  for (const ReplayedStep& step : real->restoration.steps) EXPECT_FALSE(step.trigger);
  EXPECT_EQ(run->engine->state().closures()[0].state, ClosureState::kRevoked);
  // The dry run said exactly what the rollback did.
  EXPECT_EQ(dry->restoration.record.replayed_inputs, record.replayed_inputs);
  EXPECT_EQ(dry->moved.moved, real->moved.moved);
  EXPECT_GT(real->moved.moved, 0);
  // Replayed with the input forced to no closure: the map a run without the
  // proposal reaches.
  const auto after = Poses(run->engine->state());
  const auto reference = Poses(never->engine->state());
  ASSERT_EQ(after.size(), reference.size());
  for (size_t i = 0; i < after.size(); ++i) {
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(after[i][c], reference[i][c], 1e-9) << i << " " << c;
  }

  // Revoked: a second rollback is refused, and so is an unknown closure.
  EXPECT_EQ(run->engine->Rollback(closure, "operator:ana", "", false, 6, run->history)
                .status()
                .code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(run->engine->Rollback(ClosureId(99), "operator:ana", "", true, 6, run->history)
                .status()
                .code(),
            absl::StatusCode::kNotFound);
  EXPECT_TRUE(run->engine->usable());
}

TEST(MapEngineTest, AFailedRestorationLeavesTheEngineUnusableAndAFailedCheckDoesNot) {
  std::unique_ptr<EngineRun> run = Start(OutAndBack(true));
  const ClosureId closure = run->engine->state().closures()[0].id;
  // No version history at all: refused before anything changes.
  FakeHistory empty;
  EXPECT_EQ(run->engine->Rollback(closure, "operator:ana", "", false, 5, empty).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_TRUE(run->engine->usable());
  // The journal lost its inputs: the rewind happened, the replay cannot.
  run->history.ForgetInputs();
  EXPECT_EQ(
      run->engine->Rollback(closure, "operator:ana", "", false, 5, run->history).status().code(),
      absl::StatusCode::kDataLoss);
  EXPECT_FALSE(run->engine->usable());
  absl::StatusOr<PreparedKeyframe> next = PrepareKeyframe(OutAndBack(false)[0], EngineOptions{});
  ASSERT_TRUE(next.ok());
  next->input.seq = 100;
  EXPECT_EQ(run->engine->Process(*next, 6, run->history).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace loopmap
