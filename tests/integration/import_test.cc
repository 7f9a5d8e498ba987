// `loopmap import`: a g2o pose graph streamed into a real loopmapd as one
// robot's keyframes, its loop edges proposed to the server and decided there.
#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "absl/strings/str_format.h"
#include "core/types.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/testing/server_test.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;

class ImportTest : public testing::ServerTest {
 protected:
  ImportTest() : ServerTest("loopmap-import") {}
};

// A 4 x 4 m square whose odometry turns 0.02 rad too far at every metre, so
// it ends about 1 m from where it started; the loop edge says node 16 is
// back at node 0.
std::string SquareWithOneLoop() {
  std::string g2o;
  for (int i = 0; i < 16; ++i) {
    const double turn = ((i + 1) % 4 == 0 ? M_PI / 2 : 0.0) + 0.02;
    absl::StrAppendFormat(&g2o, "EDGE_SE2 %d %d 1 0 %.17g 100 0 0 100 0 400\n", i, i + 1, turn);
  }
  g2o += "EDGE_SE2 0 16 0 0 0 400 0 0 400 0 1600\n";
  return g2o;
}

TEST_F(ImportTest, AGraphFileBecomesAMapWhoseLoopTheServerAccepted) {
  const CommandResult r =
      Run({"import", "--map", "square", "--quiet", WriteFile("square.g2o", SquareWithOneLoop())});
  ASSERT_TRUE(r.status.success()) << r.err;
  EXPECT_NE(r.out.find("sent 17, acked 17"), std::string::npos) << r.out;
  const CommandResult closures = Run({"closures", "--map", "square", "--json"});
  ASSERT_TRUE(closures.status.success()) << closures.err;
  const nlohmann::json list = nlohmann::json::parse(closures.out, nullptr, false);
  ASSERT_TRUE(list.is_array()) << closures.out;
  ASSERT_EQ(list.size(), 1u) << closures.out;
  EXPECT_EQ(list[0].value("state", ""), "accepted") << list[0].dump();
  EXPECT_EQ(list[0].value("query_node", -1), 16);
  EXPECT_EQ(list[0].value("matched_node", -1), 0);
  // Odometry alone leaves node 16 about 1 m from the start (the first
  // keyframe's pose is the map origin); the accepted loop pulls it back.
  const CommandResult graph = Run({"graph", "--map", "square", "--json"});
  ASSERT_TRUE(graph.status.success()) << graph.err;
  const nlohmann::json g = nlohmann::json::parse(graph.out, nullptr, false);
  ASSERT_TRUE(g.is_object()) << graph.out.substr(0, 500);
  ASSERT_EQ(g["nodes"].size(), 17u);
  const nlohmann::json& last = g["nodes"][16]["pose"];
  EXPECT_LT(std::hypot(last.value("x", 9.0), last.value("y", 9.0)), 0.05) << last.dump();
  // Where odometry alone puts it: the edges above, chained.
  Pose2 odometry;
  for (int i = 0; i < 16; ++i) {
    odometry = Compose(odometry, {1.0, 0.0, ((i + 1) % 4 == 0 ? M_PI / 2 : 0.0) + 0.02});
  }
  EXPECT_GT(std::hypot(odometry.x, odometry.y), 0.5);
}

// A node with several loop edges keeps them all: `loopmap import` lets its map
// close as many loops per keyframe as the file has on one node, each still
// gated by the server.
TEST_F(ImportTest, EveryLoopOfANodeWithSeveralIsKept) {
  const std::string g2o = SquareWithOneLoop() + "EDGE_SE2 1 16 -1 0 0 400 0 0 400 0 1600\n";
  const CommandResult r = Run({"import", "--map", "square2", "--quiet", WriteFile("two.g2o", g2o)});
  ASSERT_TRUE(r.status.success()) << r.err;
  EXPECT_NE(r.out.find("sent 17, acked 17, last acked seq 16, closures 2"), std::string::npos)
      << r.out;
  const CommandResult closures = Run({"closures", "--map", "square2", "--json"});
  ASSERT_TRUE(closures.status.success()) << closures.err;
  const nlohmann::json list = nlohmann::json::parse(closures.out, nullptr, false);
  ASSERT_TRUE(list.is_array()) << closures.out;
  ASSERT_EQ(list.size(), 2u) << closures.out;
  std::set<int64_t> matched;
  for (const nlohmann::json& c : list) {
    EXPECT_EQ(c.value("state", ""), "accepted") << c.dump();
    EXPECT_EQ(c.value("query_node", -1), 16) << c.dump();
    matched.insert(c.value("matched_node", int64_t{-1}));
  }
  EXPECT_EQ(matched, (std::set<int64_t>{0, 1}));
  // Both loop edges are in the map, which satisfies both.
  const CommandResult graph = Run({"graph", "--map", "square2", "--json"});
  ASSERT_TRUE(graph.status.success()) << graph.err;
  const nlohmann::json g = nlohmann::json::parse(graph.out, nullptr, false);
  ASSERT_TRUE(g.is_object()) << graph.out.substr(0, 500);
  ASSERT_EQ(g["nodes"].size(), 17u);
  ASSERT_EQ(g["edges"].size(), 18u) << g["edges"].dump();
  const nlohmann::json& last = g["nodes"][16]["pose"];
  EXPECT_LT(std::hypot(last.value("x", 9.0), last.value("y", 9.0)), 0.05) << last.dump();
}

// Anisotropic, correlated information (a scan matcher's, intel's) reaches
// the map's edges through the keyframes' covariances and comes back out of
// `loopmap graph --g2o` as the file stated it.
TEST_F(ImportTest, AnEdgesFullInformationSurvivesImportAndExport) {
  std::string g2o;
  for (int i = 0; i < 16; ++i) {
    const double turn = ((i + 1) % 4 == 0 ? M_PI / 2 : 0.0) + 0.02;
    absl::StrAppendFormat(&g2o, "EDGE_SE2 %d %d 1 0 %.17g 100 20 -3 400 5 900\n", i, i + 1, turn);
  }
  g2o += "EDGE_SE2 0 16 0 0 0 400 -50 10 900 -20 1600\n";
  const CommandResult r = Run({"import", "--map", "aniso", "--quiet", WriteFile("aniso.g2o", g2o)});
  ASSERT_TRUE(r.status.success()) << r.err;
  EXPECT_NE(r.out.find("closures 1"), std::string::npos) << r.out;
  const CommandResult graph = Run({"graph", "--map", "aniso", "--g2o"});
  ASSERT_TRUE(graph.status.success()) << graph.err;
  std::istringstream lines(graph.out);
  std::string line;
  int edges = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("EDGE_SE2 ", 0) != 0) continue;
    std::istringstream fields(line.substr(9));
    int from = 0, to = 0;
    double x = 0, y = 0, theta = 0, info[6];
    fields >> from >> to >> x >> y >> theta;
    for (double& value : info) fields >> value;
    ASSERT_TRUE(fields) << line;
    const bool loop = to != from + 1;
    const double want[6] = {loop ? 400.0 : 100.0, loop ? -50.0 : 20.0, loop ? 10.0 : -3.0,
                            loop ? 900.0 : 400.0, loop ? -20.0 : 5.0,  loop ? 1600.0 : 900.0};
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(info[k], want[k], 1e-9 * std::abs(want[k])) << line;
    ++edges;
  }
  EXPECT_EQ(edges, 17) << graph.out;
}

TEST_F(ImportTest, ABadFileNamesItsLineAndCreatesNoMap) {
  const CommandResult r = Run({"import", "--map", "broken",
                               WriteFile("bad.g2o",
                                         "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
                                         "EDGE_SE2 1 2 oops 0 0 1 0 0 1 0 1\n")});
  EXPECT_EQ(r.status.code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.g2o:2"), std::string::npos) << r.err;
  const CommandResult gap = Run({"import", "--map", "broken",
                                 WriteFile("gap.g2o",
                                           "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
                                           "EDGE_SE2 5 6 1 0 0 1 0 0 1 0 1\n")});
  EXPECT_EQ(gap.status.code, 2) << gap.err;
  EXPECT_NE(gap.err.find("node 5 has no odometry edge from node 1"), std::string::npos) << gap.err;
  const CommandResult maps = Run({"map", "list", "--json"});
  ASSERT_TRUE(maps.status.success()) << maps.err;
  EXPECT_EQ(maps.out.find("broken"), std::string::npos) << maps.out;
}

TEST_F(ImportTest, AnExistingMapIsNotOverwritten) {
  ASSERT_TRUE(Run({"map", "create", "taken"}).status.success());
  const CommandResult r =
      Run({"import", "--map", "taken", WriteFile("square.g2o", SquareWithOneLoop())});
  EXPECT_FALSE(r.status.success());
  EXPECT_NE(r.err.find("taken"), std::string::npos) << r.err;
  const CommandResult maps = Run({"map", "list", "--json"});
  ASSERT_TRUE(maps.status.success());
  const nlohmann::json list = nlohmann::json::parse(maps.out, nullptr, false);
  ASSERT_TRUE(list.is_array()) << maps.out;
  for (const nlohmann::json& m : list) {
    if (m.value("name", "") == "taken") {
      EXPECT_EQ(m.value("node_count", -1), 0) << m.dump();
    }
  }
}

}  // namespace
}  // namespace loopmap
