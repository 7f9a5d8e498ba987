// Real false loops: the RRR Bicocca 25b graphs (false-loops/bicocca-b25b, 41
// BoW confidence thresholds, 446 loops and ~45 % false at 0.0, none false at
// >= 0.5). Per threshold: trajectory error against the GPS ground truth
// (vertex k's time from timestamps/, GT interpolated linearly, rigid 2-D
// alignment, position RMSE) of the plain least-squares solve and of
// RejectOutlierLoops, and how many false loops (GT distance > 5 m in
// loop_labels_DERIVED.csv) each keeps. Issue 4's target, asserted: at 0.0 the
// robust error is no worse than the 0.5 graph's plus 10 %. Every 0.1 the
// alternatives (incremental with prior 1, incremental without the pairwise
// prefilter, gate+DCS) are printed for comparison. Label eval.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "Eigen/SVD"
#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

struct Truth {
  std::vector<bool> valid;  // Per graph vertex.
  std::vector<Eigen::Vector2d> position;
};

Truth LoadTruth(const std::string& dir, int num_vertices) {
  std::vector<double> stamps;
  std::ifstream ts(dir + "/timestamps/B25b_timestamps.txt");
  for (double t; ts >> t;) stamps.push_back(t);
  std::vector<std::pair<double, Eigen::Vector2d>> gt;
  std::ifstream csv(dir + "/timestamps/Bicocca_2009-02-25b-GT-extended.csv");
  for (std::string line; std::getline(csv, line);) {
    double t, x, y, th;
    if (std::sscanf(line.c_str(), "%lf, %lf, %lf, %lf", &t, &x, &y, &th) == 4) {
      gt.push_back({t, {x, y}});
    }
  }
  Truth truth;
  truth.valid.assign(num_vertices, false);
  truth.position.assign(num_vertices, Eigen::Vector2d::Zero());
  size_t g = 0;
  for (int k = 0; k < num_vertices && k < static_cast<int>(stamps.size()); ++k) {
    while (g + 1 < gt.size() && gt[g + 1].first < stamps[k]) ++g;
    if (g + 1 >= gt.size() || stamps[k] < gt[g].first) continue;
    const double a = (stamps[k] - gt[g].first) / (gt[g + 1].first - gt[g].first);
    truth.position[k] = (1 - a) * gt[g].second + a * gt[g + 1].second;
    truth.valid[k] = true;
  }
  return truth;
}

// Position RMSE after the best rigid 2-D alignment (Umeyama, no scale).
double AlignedRmse(const std::vector<Pose2>& poses, const Truth& truth) {
  Eigen::Vector2d mean_p = Eigen::Vector2d::Zero(), mean_q = Eigen::Vector2d::Zero();
  int n = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    if (!truth.valid[k]) continue;
    mean_p += Eigen::Vector2d(poses[k].x, poses[k].y);
    mean_q += truth.position[k];
    ++n;
  }
  mean_p /= n;
  mean_q /= n;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (size_t k = 0; k < poses.size(); ++k) {
    if (!truth.valid[k]) continue;
    cov += (truth.position[k] - mean_q) *
           (Eigen::Vector2d(poses[k].x, poses[k].y) - mean_p).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix2d d = Eigen::Matrix2d::Identity();
  if (Eigen::Matrix2d(svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(1, 1) = -1;
  const Eigen::Matrix2d R = svd.matrixU() * d * svd.matrixV().transpose();
  double sum = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    if (!truth.valid[k]) continue;
    const Eigen::Vector2d p(poses[k].x, poses[k].y);
    sum += (R * (p - mean_p) + mean_q - truth.position[k]).squaredNorm();
  }
  return std::sqrt(sum / n);
}

// (threshold text, i, j) -> GT distance, for every loop of every file.
std::map<std::string, std::map<std::pair<int64_t, int64_t>, double>> LoadLabels(
    const std::string& dir) {
  std::map<std::string, std::map<std::pair<int64_t, int64_t>, double>> labels;
  std::ifstream csv(dir + "/loop_labels_DERIVED.csv");
  for (std::string line; std::getline(csv, line);) {
    char thr[16];
    long long i, j;
    double d;
    if (std::sscanf(line.c_str(), "%15[^,],%lld,%lld,%lf", thr, &i, &j, &d) == 4) {
      labels[thr][{i, j}] = d;
    }
  }
  return labels;
}

struct Row {
  double plain_rmse, robust_rmse;
  int loops, false_loops, plain_false, robust_false, robust_true_kept, true_loops;
  double plain_ms, robust_ms;
};

TEST(RobustBicoccaEvalTest, RobustPipelineAtThresholdZeroMatchesTheCleanGraph) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("false-loops/bicocca-b25b/B25b_0.000.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  const std::string dir = path->parent_path().string();
  const auto labels = LoadLabels(dir);
  std::map<std::string, Row> rows;
  std::optional<Truth> truth;
  for (int t = 0; t <= 40; ++t) {
    char thr[16];
    std::snprintf(thr, sizeof(thr), "%.3f", t * 0.025);
    absl::StatusOr<Se2GraphFile> graph =
        ReadSe2GraphFile(dir + "/B25b_" + std::string(thr) + ".g2o");
    ASSERT_TRUE(graph.ok()) << graph.status();
    if (!truth) truth = LoadTruth(dir, graph->problem.num_nodes());
    Row row{};
    std::vector<bool> is_false(graph->problem.edges.size(), false);
    const auto& file_labels = labels.at(thr);
    for (size_t k = 0; k < graph->problem.edges.size(); ++k) {
      const Se2Edge& e = graph->problem.edges[k];
      if (IsOdometryEdge(e)) continue;
      ++row.loops;
      const auto it =
          file_labels.find({graph->file_ids[e.from.value()], graph->file_ids[e.to.value()]});
      is_false[k] = it != file_labels.end() && it->second > 5.0;
      row.false_loops += is_false[k] ? 1 : 0;
      row.true_loops += (it != file_labels.end() && it->second < 2.0) ? 1 : 0;
    }
    absl::StatusOr<Se2OptimizerResult> plain = OptimizeSe2(graph->problem);
    ASSERT_TRUE(plain.ok());
    absl::StatusOr<OutlierRejectionResult> robust = RejectOutlierLoops(graph->problem);
    ASSERT_TRUE(robust.ok()) << robust.status();
    row.plain_false = row.false_loops;
    for (size_t k = 0; k < is_false.size(); ++k) {
      if (IsOdometryEdge(graph->problem.edges[k])) continue;
      if (is_false[k] && robust->keep[k]) ++row.robust_false;
      if (!is_false[k] && robust->keep[k]) ++row.robust_true_kept;
    }
    row.plain_rmse = AlignedRmse(plain->poses, *truth);
    row.robust_rmse = AlignedRmse(robust->poses, *truth);
    row.plain_ms = plain->summary.solve_seconds * 1e3;
    row.robust_ms = robust->total_seconds * 1e3;
    std::printf(
        "thr %s: loops %3d (false %3d) | plain LS: ATE %7.3f m, %6.1f ms | default: ATE %7.3f m, "
        "false kept %3d, non-false kept %3d/%3d, %6.1f ms\n",
        thr, row.loops, row.false_loops, row.plain_rmse, row.plain_ms, row.robust_rmse,
        row.robust_false, row.robust_true_kept, row.loops - row.false_loops, row.robust_ms);
    // The other configurations, every 0.1, printed for comparison.
    if (t % 4 == 0) {
      struct Alternative {
        const char* name;
        OutlierRejectionOptions options;
      };
      std::vector<Alternative> alternatives(3);
      alternatives[0].name = "incremental, prior 1";
      alternatives[0].options.method = OutlierRejectionOptions::Method::kIncremental;
      alternatives[0].options.incremental.variance_factor_prior = 1.0;
      alternatives[1].name = "incremental, no prefilter";
      alternatives[1].options.method = OutlierRejectionOptions::Method::kIncremental;
      alternatives[1].options.use_gate = false;
      alternatives[2].name = "gate+dcs";
      alternatives[2].options.method = OutlierRejectionOptions::Method::kGateRobust;
      for (const Alternative& alt : alternatives) {
        absl::StatusOr<OutlierRejectionResult> r = RejectOutlierLoops(graph->problem, alt.options);
        ASSERT_TRUE(r.ok()) << r.status();
        int false_kept = 0, true_kept = 0;
        for (size_t k = 0; k < is_false.size(); ++k) {
          if (IsOdometryEdge(graph->problem.edges[k]) || !r->keep[k]) continue;
          (is_false[k] ? false_kept : true_kept)++;
        }
        std::printf("    %-28s ATE %7.3f m, false kept %3d, non-false kept %3d, %6.1f ms\n",
                    alt.name, AlignedRmse(r->poses, *truth), false_kept, true_kept,
                    r->total_seconds * 1e3);
      }
    }
    rows[thr] = row;
  }
  const Row& zero = rows.at("0.000");
  const Row& half = rows.at("0.500");
  std::printf("target: robust ATE at 0.0 = %.3f m <= 1.1 x plain ATE at 0.5 (%.3f m) = %.3f m\n",
              zero.robust_rmse, half.plain_rmse, 1.1 * half.plain_rmse);
  EXPECT_LE(zero.robust_rmse, 1.1 * half.plain_rmse);
}

}  // namespace
}  // namespace loopmap
