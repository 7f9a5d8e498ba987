// The metric step of a panorama closure: RANSAC + Umeyama on the verified
// matches with per-column depth (core/verification/panorama_registration.h),
// against the baseline it replaces in the same run, the position-only
// constraint ("the robot stands on the matched node", heading from the column
// shift). Pairs are rendered by the simulator in its "loop" world: a node on a
// corridor and a revisit 0.05-1 m away at any heading, as the server sees
// them (features extracted once, VerifyPanoramaPair with the engine's options).
// Prints JSON: latency of verification and of registration (p50/p99), and the
// translation / yaw error of both constraints against the truth, overall and
// by offset; writes an SVG of error against offset.
//   panorama_registration_bench [--pairs N] [--svg PATH]
// (default 2000 pairs, panorama_registration.svg.)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "base/json_number.h"
#include "bench/log_log_svg.h"
#include "bench/percentile.h"
#include "client/sim/renderer.h"
#include "client/sim/world.h"
#include "core/engine/engine_options.h"
#include "core/verification/image_features.h"
#include "core/verification/panorama_registration.h"
#include "core/verification/panorama_verifier.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Median(std::vector<double> v) { return Percentile(std::move(v), 0.5); }

double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

struct PairResult {
  double offset_m = 0;    // True distance between the two poses.
  bool verified = false;  // VerifyPanoramaPair accepted it.
  int inliers = 0;
  bool registered = false;      // RegisterPanoramaPair accepted it.
  double metric_error_m = 0;    // |t_metric - t_true|.
  double metric_yaw_error = 0;  // |yaw_metric - yaw_true|.
  double position_error_m = 0;  // |0 - t_true| = offset.
  double shift_yaw_error = 0;   // |column-shift heading - yaw_true|.
  double verify_ms = 0, register_ms = 0;
};

// A pose in the loop world's bottom corridor or middle corridor, clear of the
// walls by at least 0.4 m.
Pose2 RandomPlace(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double heading = (2 * u(rng) - 1) * std::numbers::pi;
  if (u(rng) < 0.6) return {-6.5 + 13.0 * u(rng), -1.0 + 2.0 * u(rng), heading};
  return {-1.0 + 2.0 * u(rng), 1.0 + 6.5 * u(rng), heading};
}

int Main(int argc, char** argv) {
  int pairs = 2000;
  std::string svg_path = "panorama_registration.svg";
  CLI::App app(
      "A panorama closure's metric pose (RANSAC + Umeyama on depth) against the position-only "
      "constraint, on simulator-rendered pairs",
      "panorama_registration_bench");
  app.add_option("--pairs", pairs, "rendered pairs")->check(AtLeast(1))->capture_default_str();
  app.add_option("--svg", svg_path, "chart to write")->capture_default_str();
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return *exit_code;
  absl::StatusOr<sim::World> world = sim::MakeWorld("loop");
  if (!world.ok()) {
    std::fprintf(stderr, "%s\n", std::string(world.status().message()).c_str());
    return 1;
  }
  const EngineOptions engine;
  const PanoramaRegistrationOptions registration_options = engine.detection.registration;
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<PairResult> results;
  for (int k = 0; k < pairs; ++k) {
    if (k % 50 == 0) std::fprintf(stderr, "  pair %d/%d\n", k, pairs);
    const Pose2 node = RandomPlace(rng);
    const double r = 0.05 + 0.95 * u(rng), a = 2 * std::numbers::pi * u(rng);
    const Pose2 revisit{node.x + r * std::cos(a), node.y + r * std::sin(a),
                        (2 * u(rng) - 1) * std::numbers::pi};
    const sim::Panorama seen_then = sim::RenderPanorama(*world, node);
    const sim::Panorama seen_now = sim::RenderPanorama(*world, revisit);
    absl::StatusOr<ImageFeatures> then = ExtractFeatures(seen_then.image, engine.panorama_features);
    absl::StatusOr<ImageFeatures> now = ExtractFeatures(seen_now.image, engine.panorama_features);
    if (!then.ok() || !now.ok()) continue;
    PairResult p;
    const Pose2 truth = Between(node, revisit);  // T_matched_query.
    p.offset_m = std::hypot(truth.x, truth.y);
    Clock::time_point t0 = Clock::now();
    const PanoramaVerification verification = VerifyPanoramaPair(*now, *then, engine.verifier);
    p.verify_ms = Ms(Clock::now() - t0);
    p.verified = verification.accepted;
    p.inliers = verification.inliers;
    if (!p.verified) {
      results.push_back(p);
      continue;
    }
    p.position_error_m = p.offset_m;
    p.shift_yaw_error = std::abs(WrapAngle(verification.heading_change_rad - truth.theta));
    t0 = Clock::now();
    absl::StatusOr<RigidRegistration> registration =
        RegisterPanoramaPair(*now, seen_now.depth, *then, seen_then.depth,
                             verification.inlier_matches, registration_options);
    p.register_ms = Ms(Clock::now() - t0);
    // As the server takes it (else position-only).
    p.registered =
        registration.ok() && MetricPoseProblem(*registration, verification.heading_change_rad,
                                               engine.verifier.heading_tolerance_rad)
                                 .empty();
    if (p.registered) {
      p.metric_error_m =
          std::hypot(registration->planar.x - truth.x, registration->planar.y - truth.y);
      p.metric_yaw_error = std::abs(WrapAngle(registration->planar.theta - truth.theta));
    }
    results.push_back(p);
  }

  // Summaries over the pairs the server would make metric (>= 100 inliers)
  // and over every verified pair.
  auto summary = [&](int min_inliers) {
    std::vector<double> metric, metric_yaw, position, shift_yaw, verify, reg;
    int verified = 0, registered = 0;
    for (const PairResult& p : results) {
      if (!p.verified || p.inliers < min_inliers) continue;
      ++verified;
      position.push_back(p.position_error_m);
      shift_yaw.push_back(p.shift_yaw_error);
      reg.push_back(p.register_ms);
      if (!p.registered) continue;
      ++registered;
      metric.push_back(p.metric_error_m);
      metric_yaw.push_back(p.metric_yaw_error);
    }
    return nlohmann::ordered_json{
        {"min_inliers", min_inliers},
        {"verified", verified},
        {"registered", registered},
        {"metric",
         {{"translation_error_m",
           {{"median", JsonNumber(Median(metric))},
            {"p90", JsonNumber(Percentile(metric, 0.9))},
            {"max", JsonNumber(Max(metric))}}},
          {"yaw_error_rad",
           {{"median", JsonNumber(Median(metric_yaw))},
            {"p90", JsonNumber(Percentile(metric_yaw, 0.9))}}}}},
        {"position_only",
         {{"translation_error_m",
           {{"median", JsonNumber(Median(position))},
            {"p90", JsonNumber(Percentile(position, 0.9))},
            {"max", JsonNumber(Max(position))}}},
          {"yaw_error_rad",
           {{"median", JsonNumber(Median(shift_yaw))},
            {"p90", JsonNumber(Percentile(shift_yaw, 0.9))}}}}},
        {"register_ms",
         {{"p50", JsonNumber(Percentile(reg, 0.5))}, {"p99", JsonNumber(Percentile(reg, 0.99))}}}};
  };
  std::vector<double> verify_ms;
  for (const PairResult& p : results) verify_ms.push_back(p.verify_ms);

  // Median error by offset bin (0.1 m wide), both constraints.
  SvgPanel panel{"closure constraint error against the truth (loop world)",
                 "true offset between the two panoramas (m)",
                 "translation error (m), median",
                 {}};
  SvgSeries metric_series{"RANSAC + Umeyama on depth (>= 100 inliers)", "#1f77b4", {}};
  SvgSeries position_series{"position-only baseline", "#d62728", {}};
  nlohmann::ordered_json bins = nlohmann::ordered_json::array();
  for (int b = 0; b < 10; ++b) {
    const double lo = 0.1 * b, hi = lo + 0.1;
    std::vector<double> m, pos;
    for (const PairResult& p : results) {
      if (p.offset_m < lo || p.offset_m >= hi || !p.verified || p.inliers < 100) continue;
      pos.push_back(p.position_error_m);
      if (p.registered) m.push_back(p.metric_error_m);
    }
    if (m.empty() || pos.empty()) continue;
    const double centre = 0.5 * (lo + hi);
    metric_series.points.push_back({centre, std::max(Median(m), 1e-4)});
    position_series.points.push_back({centre, Median(pos)});
    // The bin's edges to one decimal, as labels (0.3, not 0.30000000000000004).
    const auto edge = [](double x) { return std::round(x * 10) / 10; };
    bins.push_back({{"offset_m", {edge(lo), edge(hi)}},
                    {"pairs", static_cast<int>(pos.size())},
                    {"metric_median_m", JsonNumber(Median(m))},
                    {"position_only_median_m", JsonNumber(Median(pos))}});
  }
  panel.series = {metric_series, position_series};
  std::ofstream(svg_path) << LogLogSvg({panel});

  const nlohmann::ordered_json out = {{"bench", "panorama_registration"},
                                      {"world", "loop"},
                                      {"pairs", static_cast<int>(results.size())},
                                      {"verify_ms",
                                       {{"p50", JsonNumber(Percentile(verify_ms, 0.5))},
                                        {"p99", JsonNumber(Percentile(verify_ms, 0.99))}}},
                                      {"server_metric_pairs", summary(100)},
                                      {"all_verified_pairs", summary(engine.verifier.min_inliers)},
                                      {"by_offset", bins},
                                      {"svg", svg_path}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) { return loopmap::Main(argc, argv); }
