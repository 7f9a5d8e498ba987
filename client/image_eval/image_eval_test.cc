// Fast check of the evaluation harness on 8 real images: 1-4 and their
// revisits 41-44 (samples_GT.bmp: 41..44 close loops with 1..4).
#include "client/image_eval/image_eval.h"

#include <filesystem>
#include <string>

#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

TEST(ImageEvalTest, RejectsInvalidOptions) {
  ImageEvalOptions options;
  EXPECT_FALSE(options.Validate().ok());
  options.dir = "/nonexistent";
  options.image_ids = {3, 2};
  EXPECT_FALSE(options.Validate().ok());
  options.image_ids = {};
  EXPECT_EQ(RunImageEval(options).status().code(), absl::StatusCode::kNotFound);
}

TEST(ImageEvalTest, RevisitsOfTheFirstImagesAreFoundOnASmallRealDataSubset) {
  const absl::StatusOr<std::filesystem::path> dir =
      testing::RealDataPath("images/rtabmap-samples-lcd");
  ASSERT_TRUE(dir.ok()) << dir.status();
  ImageEvalOptions options;
  options.dir = dir->string();
  options.image_ids = {1, 2, 3, 4, 41, 42, 43, 44};
  auto report = RunImageEval(options);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->images, 8);
  EXPECT_EQ(report->queries_with_loop, 4);
  ASSERT_EQ(report->methods.size(), 9u);
  for (const MethodReport& m : report->methods) {
    EXPECT_EQ(m.pr.positives, 4) << m.name;
    // Every revisit has one of at most 4 older images as its loop.
    EXPECT_DOUBLE_EQ(m.recall_at_5, 1.0) << m.name;
  }
  const MethodReport& bow_pipeline = report->methods[3];
  EXPECT_EQ(bow_pipeline.name, "bow_pipeline");
  EXPECT_DOUBLE_EQ(bow_pipeline.recall_at_1, 1.0);
  EXPECT_DOUBLE_EQ(bow_pipeline.pr.recall_at_full_precision, 1.0);
  EXPECT_GT(bow_pipeline.verification_success_rate, 0.7);
  const std::string json = ImageEvalReportToJson(*report, options);
  EXPECT_NE(json.find("\"bow_pipeline\""), std::string::npos);
}

}  // namespace
}  // namespace loopmap
