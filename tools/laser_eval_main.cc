// loopmap_laser_eval --log FILE.log.gz [--log ...] [--json OUT] [--png OUT]
//     [--max-scans N] [--cell reach|hits] [--candidates N] [--max-range M]
//     [--min-overlap F] [--max-residual M] [--max-distance D] [--verify N]
//     [--min-condition C] [--max-correction M]
// (`loopmap_laser_eval --help` lists the defaults.)
// Offline Scan Context + PLICP loop-closure evaluation on CARMEN logs
// (client/datasets/laser_loop_eval.h states the protocol). Prints one JSON
// object per log (an array when several) and draws their PR curves.
// It measures the descriptor and the registration on their own, with their
// own thresholds, against corrected poses: NOT the server's detector
// (DetectLaser: free-space agreement, variance gate, backend quarantine),
// whose recall at zero false closures is higher. For that, stream the log:
// `loopmap replay --format carmen LOG.gz`, or tests/carmen_eval_test.cc,
// whose table gives each run's revisit recall.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/datasets/carmen_reader.h"
#include "client/datasets/laser_loop_eval.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

std::string Basename(const std::string& path) {
  std::string b = path.substr(path.find_last_of('/') + 1);
  for (const char* suffix : {".gz", ".log", "-corrected"}) {
    const std::string s(suffix);
    if (b.size() > s.size() && b.compare(b.size() - s.size(), s.size(), s) == 0) {
      b.resize(b.size() - s.size());
    }
  }
  return b;
}

bool DrawCurves(const std::vector<LaserLoopEvalReport>& reports, const std::string& path) {
  const int w = 640, h = 480, m = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double recall, double precision) {
    return cv::Point(m + static_cast<int>(recall * (w - 2 * m)),
                     h - m - static_cast<int>(precision * (h - 2 * m)));
  };
  cv::rectangle(img, px(0, 0), px(1, 1), cv::Scalar(0, 0, 0), 1);
  for (int k = 0; k <= 10; k += 2) {
    cv::putText(img, absl::StrCat(k / 10.0).substr(0, 3), px(k / 10.0, 0) + cv::Point(-8, 18),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
    cv::putText(img, absl::StrCat(k / 10.0).substr(0, 3), px(0, k / 10.0) + cv::Point(-30, 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  cv::putText(img, "recall", cv::Point(w / 2 - 20, h - 15), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0));
  cv::putText(img, "precision", cv::Point(5, 30), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0));
  const cv::Scalar colors[] = {{200, 0, 0}, {0, 140, 0}, {0, 0, 220}, {150, 0, 150}};
  for (size_t i = 0; i < reports.size(); ++i) {
    const cv::Scalar c = colors[i % 4];
    cv::Point prev = px(0, 1);
    for (const PrPoint& p : reports[i].pr_curve) {
      const cv::Point q = px(p.recall, p.precision);
      cv::line(img, prev, cv::Point(q.x, prev.y), c, 2);
      cv::line(img, cv::Point(q.x, prev.y), q, c, 2);
      prev = q;
    }
    char label[160];
    std::snprintf(label, sizeof(label), "%s AP %.3f R@100%%P %.3f", reports[i].log.c_str(),
                  reports[i].average_precision, reports[i].recall_at_full_precision);
    cv::putText(img, label, cv::Point(m + 10, m + 20 + 20 * static_cast<int>(i)),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, c, 1);
  }
  try {
    return cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "cannot write %s: %s\n", path.c_str(), e.what());
    return false;
  }
}

int Main(int argc, char** argv) {
  std::vector<std::string> logs;
  std::string json_path, png_path;
  LaserLoopEvalOptions options;
  CLI::App app(
      "Offline Scan Context + PLICP loop-closure evaluation on CARMEN logs: one JSON object per "
      "log (an array when several), and their PR curves",
      "loopmap_laser_eval");
  app.add_option("--log", logs, "CARMEN log (.log or .log.gz); repeat for several")
      ->required()
      ->allow_extra_args(false);  // One path per --log, as before.
  app.add_option("--json", json_path, "also write the JSON here");
  app.add_option("--png", png_path, "draw the PR curves here");
  app.add_option("--max-scans", options.max_scans, "use only the first N scans (0 = all)")
      ->check(AtLeast(0))
      ->capture_default_str();
  AddChoice(app, "--cell", options.descriptor.cell,
            {{"reach", ScanContextCell::kReach}, {"hits", ScanContextCell::kHitCount}},
            "Scan Context cell value");
  app.add_option("--candidates", options.index.num_candidates,
                 "ring-key candidates per query (ScanContextIndex)")
      ->check(AtLeast(1))
      ->capture_default_str();
  app.add_option("--verify", options.verify_candidates, "candidates verified by ICP per query")
      ->check(AtLeast(0))
      ->capture_default_str();
  app.add_option("--max-range", options.descriptor.max_range_m, "descriptor range, metres")
      ->capture_default_str();
  app.add_option("--min-overlap", options.icp.min_overlap, "ICP: least overlap ratio")
      ->capture_default_str();
  app.add_option("--max-residual", options.icp.max_mean_residual_m,
                 "ICP: largest mean residual, metres")
      ->capture_default_str();
  app.add_option("--min-condition", options.icp.min_information_condition,
                 "ICP: least information condition")
      ->capture_default_str();
  app.add_option("--max-correction", options.icp.max_linear_correction_m,
                 "ICP: largest correction, metres")
      ->capture_default_str();
  app.add_option("--max-distance", options.max_descriptor_distance,
                 "candidates farther in descriptor distance are not verified")
      ->capture_default_str();
  if (std::optional<int> exit_code = ParseFlags(app, argc, argv)) return *exit_code;
  for (const absl::Status& s : {options.descriptor.Validate(), options.index.Validate(),
                                options.icp.Validate(), options.keyframes.Validate()}) {
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 2;
    }
  }
  std::vector<LaserLoopEvalReport> reports;
  std::string json = logs.size() > 1 ? "[" : "";
  for (const std::string& path : logs) {
    absl::StatusOr<CarmenLog> log = ReadCarmenLog(path);
    if (!log.ok()) {
      std::fprintf(stderr, "%s\n", log.status().ToString().c_str());
      return 1;
    }
    if (!log->warning.empty()) std::fprintf(stderr, "warning: %s\n", log->warning.c_str());
    reports.push_back(EvaluateLaserLoops(*log, Basename(path), options));
    absl::StrAppend(&json, reports.size() > 1 ? ",\n" : "",
                    LaserLoopEvalReportJson(reports.back()));
  }
  if (logs.size() > 1) json += "]";
  std::printf("%s\n", json.c_str());
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << json << "\n";
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  if (!png_path.empty() && !DrawCurves(reports, png_path)) return 1;
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) { return loopmap::Main(argc, argv); }
