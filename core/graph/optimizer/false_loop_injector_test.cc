#include "core/graph/optimizer/false_loop_injector.h"

#include "core/graph/optimizer/loop_consistency_gate.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A straight 200-node corridor walked twice (nodes 100..199 revisit 0..99),
// with a true loop from every revisit node to its twin.
Se2Problem Corridor() {
  Se2Problem p;
  p.poses.assign(200, Pose2{});
  const Eigen::Matrix3d info = 100.0 * Eigen::Matrix3d::Identity();
  for (int k = 0; k + 1 < 200; ++k) {
    const Pose2 step = k == 99 ? Pose2{0, 0, 0} : Pose2{1, 0, 0};
    p.edges.push_back({NodeId(k), NodeId(k + 1), EdgeKind::kOdometry, step, info});
  }
  // Step 99 -> 100 is zero, so node 100 + m sits at x = 99 + m: 99 m past m.
  for (int m = 1; m < 100; ++m) {
    p.edges.push_back({NodeId(m), NodeId(100 + m), EdgeKind::kLoop, {99.0, 0, 0}, info});
  }
  return p;
}

TEST(InjectFalseLoopsTest, IsDeterministicForASeedAndAppendsOnlyLoops) {
  const Se2Problem p = Corridor();
  FalseLoopOptions o;
  o.count = 25;
  absl::StatusOr<InjectedProblem> a = InjectFalseLoops(p, o), b = InjectFalseLoops(p, o);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->injected.size(), 25u);
  EXPECT_EQ(a->problem.edges.size(), p.edges.size() + 25);
  for (size_t k = 0; k < a->injected.size(); ++k) {
    const Se2Edge& x = a->problem.edges[a->injected[k]];
    const Se2Edge& y = b->problem.edges[b->injected[k]];
    EXPECT_EQ(x.from, y.from);
    EXPECT_EQ(x.T_from_to, y.T_from_to);
    EXPECT_EQ(x.kind, EdgeKind::kLoop);
    EXPECT_GT(std::abs(x.to.value() - x.from.value()), 1);
  }
  o.seed = 2;
  absl::StatusOr<InjectedProblem> c = InjectFalseLoops(p, o);
  EXPECT_NE(c->problem.edges[c->injected[0]].T_from_to, a->problem.edges[a->injected[0]].T_from_to);
}

TEST(InjectFalseLoopsTest, LocalLoopsStayInTheWindowAndGroupsAreConsecutive) {
  const Se2Problem p = Corridor();
  FalseLoopOptions o;
  o.mode = FalseLoopOptions::Mode::kLocal;
  o.count = 50;
  absl::StatusOr<InjectedProblem> local = InjectFalseLoops(p, o);
  ASSERT_TRUE(local.ok());
  for (int k : local->injected) {
    const Se2Edge& e = local->problem.edges[k];
    EXPECT_LE(std::abs(e.to.value() - e.from.value()), o.local_window);
  }
  o.mode = FalseLoopOptions::Mode::kGrouped;
  o.group_size = 5;
  o.count = 5;
  absl::StatusOr<InjectedProblem> grouped = InjectFalseLoops(p, o);
  ASSERT_TRUE(grouped.ok());
  const Se2Edge& first = grouped->problem.edges[grouped->injected[0]];
  for (size_t k = 1; k < grouped->injected.size(); ++k) {
    const Se2Edge& e = grouped->problem.edges[grouped->injected[k]];
    EXPECT_EQ(e.from.value(), first.from.value() + static_cast<int64_t>(k));
    EXPECT_EQ(e.T_from_to, first.T_from_to);
  }
}

TEST(GateLoopClosuresTest, KeepsMutuallyConsistentLoopsAndRejectsRandomOnes) {
  FalseLoopOptions o;
  o.count = 20;
  o.seed = 3;
  absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(Corridor(), o);
  ASSERT_TRUE(injected.ok());
  absl::StatusOr<LoopGateResult> gate = GateLoopClosures(injected->problem);
  ASSERT_TRUE(gate.ok()) << gate.status();
  int true_kept = 0;
  for (size_t k = 199; k < 199 + 99; ++k) true_kept += gate->keep[k];
  EXPECT_EQ(true_kept, 99);
  int false_kept = 0;
  for (int k : injected->injected) false_kept += gate->keep[k];
  EXPECT_LE(false_kept, 2);  // Of 20; 2 happen to pass with seed 3.

  for (size_t k = 0; k < 199; ++k) EXPECT_TRUE(gate->keep[k]);  // Odometry.
  EXPECT_EQ(KeepGatedEdges(injected->problem, *gate).edges.size(),
            injected->problem.edges.size() - gate->rejected);
}

}  // namespace
}  // namespace loopmap

namespace loopmap {
namespace {

TEST(FalseLoopModeNameTest, NamesEveryMode) {
  EXPECT_EQ(FalseLoopModeName(FalseLoopOptions::Mode::kRandom), "random");
  EXPECT_EQ(FalseLoopModeName(FalseLoopOptions::Mode::kLocal), "local");
  EXPECT_EQ(FalseLoopModeName(FalseLoopOptions::Mode::kGrouped), "grouped");
}

}  // namespace
}  // namespace loopmap
