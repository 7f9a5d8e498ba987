#include "core/graph/node_diff.h"

#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(NodeDiffTest, CountsMovedAddedAndRemovedNodesLargestMoveFirst) {
  const std::vector<GraphNode> from = {{NodeId(0), {0, 0, 0}, 0},
                                       {NodeId(1), {1, 0, 0}, 0},
                                       {NodeId(2), {2, 0, 0}, 0},
                                       {NodeId(3), {3, 0, 0}, 0}};
  const std::vector<GraphNode> to = {{NodeId(0), {0, 0, 0}, 0},
                                     {NodeId(1), {1, 0.5, 0}, 0},
                                     {NodeId(2), {2, 2, 0}, 0},
                                     {NodeId(4), {9, 9, 0}, 0}};
  const NodeDiff diff = DiffNodePoses(from, to, {});
  EXPECT_EQ(diff.compared, 3);
  EXPECT_EQ(diff.moved, 2);
  EXPECT_EQ(diff.added, 1);
  EXPECT_EQ(diff.removed, 1);
  EXPECT_DOUBLE_EQ(diff.max_moved_m, 2.0);
  EXPECT_DOUBLE_EQ(diff.mean_moved_m, 1.25);
  ASSERT_EQ(diff.moves.size(), 2u);
  EXPECT_EQ(diff.moves[0].node, NodeId(2));
  EXPECT_EQ(diff.moves[1].node, NodeId(1));
}

TEST(NodeDiffTest, AHeadingChangeAloneIsAMove) {
  const std::vector<GraphNode> from = {{NodeId(0), {0, 0, 0.0}, 0}};
  const std::vector<GraphNode> to = {{NodeId(0), {0, 0, 0.2}, 0}};
  const NodeDiff diff = DiffNodePoses(from, to, {});
  EXPECT_EQ(diff.moved, 1);
  EXPECT_NEAR(diff.moves[0].turned_rad, 0.2, 1e-12);
  EXPECT_EQ(diff.max_moved_m, 0.0);
}

TEST(NodeDiffTest, ListsOnlyTheLargestMovesButCountsThemAll) {
  std::vector<GraphNode> from, to;
  for (int i = 0; i < 50; ++i) {
    from.push_back({NodeId(i), {0, 0, 0}, 0});
    to.push_back({NodeId(i), {0.01 * (i + 1), 0, 0}, 0});
  }
  const NodeDiff diff = DiffNodePoses(from, to, {.min_move_m = 1e-3, .max_listed_moves = 3});
  EXPECT_EQ(diff.moved, 50);
  EXPECT_DOUBLE_EQ(diff.max_moved_m, 0.5);
  EXPECT_NEAR(diff.mean_moved_m, 0.255, 1e-12);
  ASSERT_EQ(diff.moves.size(), 3u);
  EXPECT_EQ(diff.moves[0].node, NodeId(49));
  EXPECT_EQ(diff.moves[1].node, NodeId(48));
  EXPECT_EQ(diff.moves[2].node, NodeId(47));
}

}  // namespace
}  // namespace loopmap
