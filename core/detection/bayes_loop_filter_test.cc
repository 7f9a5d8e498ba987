#include "core/detection/bayes_loop_filter.h"

#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A corridor of 50 nodes: node i's graph neighbours are i - 1 and i + 1.
std::vector<NodeId> Chain(NodeId node) {
  std::vector<NodeId> out;
  if (node.value() > 0) out.push_back(NodeId(node.value() - 1));
  if (node.value() < 49) out.push_back(NodeId(node.value() + 1));
  return out;
}

// The retrieval of a revisit of `node`: it scores `high`, four others low.
std::vector<ScoredNode> Retrieved(int64_t node, double high) {
  std::vector<ScoredNode> c = {{NodeId(node), high}};
  for (int64_t other : {3, 17, 29, 41}) {
    if (other != node) c.push_back({NodeId(other), 0.05 + 0.01 * static_cast<double>(other % 3)});
  }
  return c;
}

TEST(BayesLoopFilterTest, WithoutEvidenceTheRobotStaysAtANewPlace) {
  BayesLoopFilter filter;
  for (int i = 0; i < 10; ++i) filter.Step({}, 50, Chain);
  EXPECT_GT(filter.new_place(), 0.5);
  EXPECT_FALSE(filter.Proposal().has_value());
}

TEST(BayesLoopFilterTest, ConsistentRevisitsAlongTheGraphBuildUpToAProposal) {
  BayesLoopFilter filter;
  for (int i = 0; i < 5; ++i) filter.Step({}, 50, Chain);
  // The robot drives past nodes 20, 21, 22, ... again.
  std::vector<double> posteriors;
  for (int64_t node = 20; node < 25; ++node) {
    filter.Step(Retrieved(node, 0.4), 50, Chain);
    const std::optional<LoopHypothesis> best = filter.Best();
    ASSERT_TRUE(best.has_value());
    EXPECT_EQ(best->node, NodeId(node));
    posteriors.push_back(best->posterior);
  }
  // One good score is not enough; a consistent sequence is.
  EXPECT_LT(posteriors.front(), 0.8);
  EXPECT_GT(posteriors.back(), 0.8);
  for (size_t i = 1; i < posteriors.size(); ++i) EXPECT_GE(posteriors[i], posteriors[i - 1] - 1e-9);
  ASSERT_TRUE(filter.Proposal().has_value());
  EXPECT_EQ(filter.Proposal()->node, NodeId(24));
  // Probabilities stay normalised.
  EXPECT_NEAR(filter.new_place() + filter.somewhere() + filter.Best()->posterior, 1.0, 0.2);
}

TEST(BayesLoopFilterTest, AnIsolatedLookAlikeIsNotProposed) {
  BayesLoopFilter filter;
  for (int i = 0; i < 5; ++i) filter.Step({}, 50, Chain);
  // Scattered high scores at unrelated nodes (perceptual aliasing): the
  // transition model does not carry belief from one to the next.
  for (int64_t node : {7, 33, 12, 45, 26}) {
    filter.Step(Retrieved(node, 0.4), 50, Chain);
    EXPECT_FALSE(filter.Proposal().has_value()) << "node " << node;
  }
}

TEST(BayesLoopFilterTest, BadOptionsAreRefused) {
  BayesFilterOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.stay_at_node = 1.5;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace loopmap
