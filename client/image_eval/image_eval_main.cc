// loopmap_image_eval --dir DATASET [--json OUT] [--png OUT] [--top_k N]
//   [--exclude_recent N] [--radius BITS] [--lookup exact|cells] [--cells N] [--probe_cells N]
//   [--min_inliers N]
//   [--model fundamental|homography] [--ransac_px PX] [--ratio R] [--mutual 0|1]
// Loop-closure precision/recall of Haar and bag-of-words retrieval, alone and
// with perspective verification, on an ordered image sequence with ground
// truth (see image_eval.h). Prints the JSON report to stdout.
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>

#include "absl/strings/str_format.h"
#include "client/image_eval/image_eval.h"
#include "client/image_eval/pr_plot.h"
#include "opencv2/imgcodecs.hpp"
#include "tools/flags.h"

int main(int argc, char** argv) {
  loopmap::ImageEvalOptions options;
  std::string json_path, png_path;
  CLI::App app(
      "Loop-closure precision/recall of Haar and bag-of-words retrieval, alone and with "
      "perspective verification, on an ordered image sequence with ground truth (JSON on stdout)",
      "loopmap_image_eval");
  app.add_option("--dir", options.dir, "dataset directory")->required();
  app.add_option("--json", json_path, "also write the JSON report here");
  app.add_option("--png", png_path, "draw the PR curves here");
  app.add_option("--top_k", options.top_k, "candidates retrieved per image")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  app.add_option("--exclude_recent", options.exclude_recent,
                 "candidates for image i are j <= i - 1 - N")
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--radius", options.vocabulary.radius_bits,
                 "vocabulary: Hamming radius of a word, bits")
      ->capture_default_str();
  loopmap::AddChoice(app, "--lookup", options.vocabulary.lookup,
                     {{"exact", loopmap::BowLookup::kExact}, {"cells", loopmap::BowLookup::kCells}},
                     "vocabulary: nearest word exactly, or among the nearest cells");
  app.add_option("--cells", options.vocabulary.cells, "vocabulary: cells (--lookup cells)")
      ->capture_default_str();
  app.add_option("--probe_cells", options.vocabulary.probe_cells,
                 "vocabulary: cells searched per descriptor (--lookup cells)")
      ->capture_default_str();
  app.add_option("--min_inliers", options.verifier.min_inliers,
                 "verification: least RANSAC inliers")
      ->capture_default_str();
  loopmap::AddChoice(app, "--model", options.verifier.model,
                     {{"fundamental", loopmap::PerspectiveModel::kFundamental},
                      {"homography", loopmap::PerspectiveModel::kHomography}},
                     "verification: geometric model");
  app.add_option("--ransac_px", options.verifier.ransac_threshold_px,
                 "verification: RANSAC threshold, pixels")
      ->capture_default_str();
  app.add_option("--ratio", options.verifier.match.ratio, "verification: Lowe ratio test")
      ->capture_default_str();
  loopmap::AddChoice(app, "--mutual", options.verifier.match.mutual_check,
                     {{"0", false}, {"1", true}}, "verification: keep mutual best matches only");
  if (std::optional<int> exit_code = loopmap::ParseFlags(app, argc, argv)) return *exit_code;
  const auto report = loopmap::RunImageEval(options);
  if (!report.ok()) {
    std::fprintf(stderr, "loopmap_image_eval: %s\n", report.status().ToString().c_str());
    return 1;
  }
  const std::string json = loopmap::ImageEvalReportToJson(*report, options);
  std::fputs(json.c_str(), stdout);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << json;
    if (!out) {
      std::fprintf(stderr, "loopmap_image_eval: cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  if (!png_path.empty()) {
    std::vector<loopmap::PrCurve> curves;
    for (const auto& m : report->methods) {
      curves.push_back({absl::StrFormat("%s AP %.3f R@100%%P %.3f", m.name, m.pr.average_precision,
                                        m.pr.recall_at_full_precision),
                        m.pr.curve});
    }
    const cv::Mat chart = loopmap::DrawPrCurves(curves, "RTAB-Map samples: loop closure PR");
    if (!cv::imwrite(png_path, chart)) {
      std::fprintf(stderr, "loopmap_image_eval: cannot write %s\n", png_path.c_str());
      return 1;
    }
  }
  return 0;
}
