// The full RTAB-Map sample evaluation (84 images), asserting the numbers this
// implementation reaches so that regressions fail. LABELS eval (slow-ish).
#include <filesystem>
#include <string>

#include "client/image_eval/image_eval.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

TEST(ImageEvalRtabmapTest, ReachesTheMeasuredPrecisionRecallOnTheRtabmapSamples) {
  const absl::StatusOr<std::filesystem::path> dir =
      testing::RealDataPath("images/rtabmap-samples-lcd");
  ASSERT_TRUE(dir.ok()) << dir.status();
  ImageEvalOptions options;
  options.dir = dir->string();
  auto report = RunImageEval(options);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->images, 84);
  ASSERT_EQ(report->methods.size(), 9u);
  for (const MethodReport& m : report->methods) {
    std::printf("%s AP %.4f R@100P %.4f R@1 %.4f R@5 %.4f verif %.4f ms %.2f\n", m.name.c_str(),
                m.pr.average_precision, m.pr.recall_at_full_precision, m.recall_at_1, m.recall_at_5,
                m.verification_success_rate, m.ms_per_query);
    // The probabilistic framework, alone and gated by verification: the
    // limits sit below what it reaches with either lookup (printed above;
    // loopmap_image_eval --lookup exact for the other), and it must not
    // regress.
    if (m.name == "bow_bayes") {
      EXPECT_GT(m.pr.average_precision, 0.90);
      EXPECT_GT(m.pr.recall_at_full_precision, 0.80);
    }
    if (m.name == "bow_bayes_gated") EXPECT_GT(m.pr.recall_at_full_precision, 0.77);
    // The full pipeline the server runs (retrieval, verification, ranking by
    // BoW score x inliers) must stay ahead of DBoW2 on the same images
    // (retrieval only, its vocabulary trained on them; run outside this
    // repository: AP 0.93-0.95, recall 0.89-0.92 at 100 % precision), hence
    // the limits. One loop query of the 44 moves the recall by 0.023.
    if (m.name == "bow_fused") {
      EXPECT_GT(m.pr.average_precision, 0.95);
      EXPECT_GT(m.pr.recall_at_full_precision, 0.92);
    }
    if (m.name == "bow_retrieval") {
      EXPECT_GT(m.pr.average_precision, 0.95);
      EXPECT_GT(m.pr.recall_at_full_precision, 0.92);
    }
  }
}

}  // namespace
}  // namespace loopmap
