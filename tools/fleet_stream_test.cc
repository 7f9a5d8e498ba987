#include "tools/fleet_stream.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

FullGraph Chain(int nodes, std::vector<std::pair<int, int>> edges) {
  FullGraph graph;
  for (int i = 0; i < nodes; ++i) graph.nodes.emplace_back().set_id(i);
  for (auto [from, to] : edges) {
    v1::GraphEdge& edge = graph.edges.emplace_back();
    edge.set_from(from);
    edge.set_to(to);
  }
  return graph;
}

TEST(CountFramesTest, EachConnectedComponentIsAFrame) {
  // Three robots' chains: 0-1-2, 3-4, 5-6-7.
  FullGraph graph = Chain(8, {{0, 1}, {1, 2}, {3, 4}, {5, 6}, {6, 7}});
  FleetFrames frames = CountFrames(graph);
  EXPECT_EQ(frames.frames, 3);
  EXPECT_EQ(frames.nodes_outside_largest, 5);
  // An inter-robot loop edge joins two of them.
  graph.edges.emplace_back().set_from(4);
  graph.edges.back().set_to(7);
  frames = CountFrames(graph);
  EXPECT_EQ(frames.frames, 2);
  EXPECT_EQ(frames.nodes_outside_largest, 3);
  EXPECT_EQ(CountFrames(FullGraph{}).frames, 0);
}

}  // namespace
}  // namespace loopmap
