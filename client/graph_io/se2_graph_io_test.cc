#include "client/graph_io/se2_graph_io.h"

#include <filesystem>

#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

constexpr char kG2o[] =
    "# a comment\n"
    "VERTEX_SE2 10 0 0 0\n"
    "VERTEX_SE2 11 1 0 0.1\n"
    "VERTEX_SE2 12 2 0.5 0.2\n"
    "FIX 10\n"
    "EDGE_SE2 10 11 1 0 0.1 10 2 3 40 5 60\n"
    "EDGE_SE2 10 12 2 0.5 0.2 10 0 0 10 0 20\n";

TEST(ParseSe2GraphTest, ReadsG2oVerticesEdgesAndFix) {
  absl::StatusOr<Se2GraphFile> g = ParseSe2Graph(kG2o, "inline.g2o");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_TRUE(g->has_vertices);
  EXPECT_EQ(g->file_ids, (std::vector<int64_t>{10, 11, 12}));
  ASSERT_EQ(g->problem.num_nodes(), 3);
  EXPECT_EQ(g->problem.poses[2], (Pose2{2, 0.5, 0.2}));
  ASSERT_EQ(g->problem.edges.size(), 2u);
  const Se2Edge& e = g->problem.edges[0];
  EXPECT_EQ(e.from, NodeId(0));
  EXPECT_EQ(e.to, NodeId(1));
  EXPECT_EQ(e.kind, EdgeKind::kOdometry);
  EXPECT_EQ(g->problem.edges[1].kind, EdgeKind::kLoop);
  // g2o order: xx xy xt yy yt tt.
  EXPECT_EQ(e.information(0, 0), 10);
  EXPECT_EQ(e.information(0, 1), 2);
  EXPECT_EQ(e.information(0, 2), 3);
  EXPECT_EQ(e.information(2, 0), 3);
  EXPECT_EQ(e.information(1, 1), 40);
  EXPECT_EQ(e.information(1, 2), 5);
  EXPECT_EQ(e.information(2, 2), 60);
  ASSERT_EQ(g->problem.fixed.size(), 1u);
  EXPECT_EQ(g->problem.fixed[0], NodeId(0));
}

TEST(ParseSe2GraphTest, ToroInformationOrderIsXxXyYyTtXtYt) {
  absl::StatusOr<Se2GraphFile> g = ParseSe2Graph(
      "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 11 12 22 33 13 23\n", "inline.graph");
  ASSERT_TRUE(g.ok()) << g.status();
  const Eigen::Matrix3d& I = g->problem.edges[0].information;
  EXPECT_EQ(I(0, 0), 11);
  EXPECT_EQ(I(0, 1), 12);
  EXPECT_EQ(I(1, 1), 22);
  EXPECT_EQ(I(2, 2), 33);
  EXPECT_EQ(I(0, 2), 13);
  EXPECT_EQ(I(1, 2), 23);
}

TEST(ParseSe2GraphTest, EdgesOnlyFileIsInitialisedByChainingOdometry) {
  absl::StatusOr<Se2GraphFile> g = ParseSe2Graph(
      "EDGE_SE2 0 1 1 0 1.5707963267948966 1 0 0 1 0 1\n"
      "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 0 2 5 5 0 1 0 0 1 0 1\n",
      "edges.g2o");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_FALSE(g->has_vertices);
  EXPECT_NEAR(g->problem.poses[1].x, 1.0, 1e-12);
  EXPECT_NEAR(g->problem.poses[2].x, 1.0, 1e-12);  // Odometry, not the loop's (5, 5).
  EXPECT_NEAR(g->problem.poses[2].y, 1.0, 1e-12);
}

TEST(ParseSe2GraphTest, ErrorsNameTheFileAndLine) {
  absl::StatusOr<Se2GraphFile> g =
      ParseSe2Graph("VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0\n", "bad.g2o");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(g.status().message().find("bad.g2o:2:"), std::string::npos) << g.status();

  g = ParseSe2Graph("VERTEX_SE2 0 0 0 x\n", "nan.g2o");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("nan.g2o:1:"), std::string::npos) << g.status();

  g = ParseSe2Graph("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", "3d.g2o");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("unknown tag"), std::string::npos) << g.status();

  g = ParseSe2Graph("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n",
                    "indef.g2o");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("indef.g2o"), std::string::npos) << g.status();
}

TEST(ReadSe2GraphFileTest, MissingFileIsNotFound) {
  EXPECT_EQ(ReadSe2GraphFile("/nonexistent/x.g2o").status().code(), absl::StatusCode::kNotFound);
}

TEST(WriteSe2GraphTest, G2oAndToroRoundTripExactly) {
  absl::StatusOr<Se2GraphFile> g = ParseSe2Graph(kG2o, "inline.g2o");
  ASSERT_TRUE(g.ok());
  for (Se2FileFormat format : {Se2FileFormat::kG2o, Se2FileFormat::kToro}) {
    const std::string text = WriteSe2Graph(*g, g->problem.poses, format);
    absl::StatusOr<Se2GraphFile> back = ParseSe2Graph(text, "written");
    ASSERT_TRUE(back.ok()) << back.status() << "\n" << text;
    EXPECT_EQ(back->file_ids, g->file_ids);
    ASSERT_EQ(back->problem.edges.size(), g->problem.edges.size());
    for (size_t k = 0; k < g->problem.edges.size(); ++k) {
      EXPECT_EQ(back->problem.edges[k].information, g->problem.edges[k].information) << k;
      EXPECT_EQ(back->problem.edges[k].T_from_to, g->problem.edges[k].T_from_to) << k;
    }
    EXPECT_EQ(back->problem.poses, g->problem.poses);
    // The gauge too (found by se2_graph_fuzzer: TORO output dropped it).
    ASSERT_FALSE(g->problem.fixed.empty());
    EXPECT_EQ(back->problem.fixed, g->problem.fixed);
  }
}

TEST(ReadSe2GraphFileTest, ReadsTheRealDataIntelGraph) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/se-sync/intel.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> g = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->problem.num_nodes(), 1728);
  EXPECT_EQ(g->problem.edges.size(), 2512u);
  EXPECT_TRUE(g->has_vertices);
}

TEST(ReadSe2GraphFileTest, ReadsTheEdgesOnlyRealDataManhattanGraph) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/se-sync/manhattan.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> g = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->problem.num_nodes(), 3500);
  EXPECT_EQ(g->problem.edges.size(), 5453u);
  EXPECT_FALSE(g->has_vertices);
  EXPECT_NE(g->problem.poses[3499], (Pose2{}));  // Chained, not left at the origin.
}

}  // namespace
}  // namespace loopmap
