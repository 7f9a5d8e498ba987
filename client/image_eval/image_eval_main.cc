// loopmap_image_eval --dir DATASET [--json OUT] [--png OUT] [--top_k N]
//   [--exclude_recent N] [--radius BITS] [--lookup exact|cells] [--cells N] [--probe_cells N]
//   [--min_inliers N]
//   [--model fundamental|homography] [--ransac_px PX] [--ratio R] [--mutual 0|1]
// Loop-closure precision/recall of Haar and bag-of-words retrieval, alone and
// with perspective verification, on an ordered image sequence with ground
// truth (see image_eval.h). Prints the JSON report to stdout.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "client/image_eval/image_eval.h"
#include "client/image_eval/pr_plot.h"
#include "opencv2/imgcodecs.hpp"

namespace {

int Usage(const char* message) {
  std::fprintf(stderr,
               "%s\nusage: loopmap_image_eval --dir DATASET [--json OUT] [--png OUT] "
               "[--top_k N] [--exclude_recent N] [--radius BITS] [--lookup exact|cells] [--cells "
               "N] [--probe_cells N] [--min_inliers N] "
               "[--model fundamental|homography] [--ransac_px PX] [--ratio R] [--mutual 0|1]\n",
               message);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  loopmap::ImageEvalOptions options;
  std::string json_path, png_path;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage(("missing value for " + flag).c_str());
    const std::string value = argv[++i];
    int number = 0;
    double real = 0.0;
    const bool numeric = absl::SimpleAtoi(value, &number);
    if (flag == "--dir") {
      options.dir = value;
    } else if (flag == "--json") {
      json_path = value;
    } else if (flag == "--png") {
      png_path = value;
    } else if (flag == "--top_k" && numeric) {
      options.top_k = number;
    } else if (flag == "--exclude_recent" && numeric) {
      options.exclude_recent = number;
    } else if (flag == "--radius" && numeric) {
      options.vocabulary.radius_bits = number;
    } else if (flag == "--lookup" && (value == "exact" || value == "cells")) {
      options.vocabulary.lookup =
          value == "exact" ? loopmap::BowLookup::kExact : loopmap::BowLookup::kCells;
    } else if (flag == "--cells" && numeric) {
      options.vocabulary.cells = number;
    } else if (flag == "--probe_cells" && numeric) {
      options.vocabulary.probe_cells = number;
    } else if (flag == "--min_inliers" && numeric) {
      options.verifier.min_inliers = number;
    } else if (flag == "--model" && (value == "fundamental" || value == "homography")) {
      options.verifier.model = value == "fundamental" ? loopmap::PerspectiveModel::kFundamental
                                                      : loopmap::PerspectiveModel::kHomography;
    } else if (flag == "--ransac_px" && absl::SimpleAtod(value, &real)) {
      options.verifier.ransac_threshold_px = real;
    } else if (flag == "--ratio" && absl::SimpleAtod(value, &real)) {
      options.verifier.match.ratio = real;
    } else if (flag == "--mutual" && (value == "0" || value == "1")) {
      options.verifier.match.mutual_check = value == "1";
    } else {
      return Usage(("bad flag " + flag + " " + value).c_str());
    }
  }
  if (options.dir.empty()) return Usage("--dir is required");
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
