// The engine's whole keyframe step (PrepareKeyframe, ComputeKeyframeEdit,
// MapState::Apply: Scan Context, the gates, ICP verification, the graph
// correction) for every keyframe of a real CARMEN log, with scan-registered
// odometry edges and the gate over both nodes' variances (the default) and,
// as the baseline in the same run, as before them (the odometry alone, the
// query's variance gate at 1.0), with each change on its own between. No
// storage or gRPC: what the map's writer thread spends per keyframe.
//
//   laser_keyframe_bench [--log intel|aces|freiburg-079] [--drift F] [--seed N]
//
// Prints one JSON object: per configuration the keyframes, closures, the
// per-keyframe wall time p50 / p99 / max and the total, and the scan
// registration's own share (one FuseScanOdometry per keyframe, timed apart).
// Data from LOOPMAP_DATA (tests/testing/real_data.h): an error when absent.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "base/json_number.h"
#include "bench/percentile.h"
#include "client/datasets/carmen_reader.h"
#include "client/datasets/keyframe_selector.h"
#include "client/datasets/odometry_drift.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/prepare_keyframe.h"
#include "core/engine/scan_odometry.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

struct Result {
  int keyframes = 0;
  int closures = 0;
  std::vector<double> step_ms;
  double total_ms = 0.0;
};

// The pipeline as configured by `options`.
Result Stream(const std::vector<const CarmenScan*>& scans, const std::vector<Pose2>& odometry,
              const EngineOptions& options, const char* name) {
  MapState state{MapId(1), "bench"};
  Result result;
  const auto start = std::chrono::steady_clock::now();
  for (size_t k = 0; k < scans.size(); ++k) {
    KeyframeInput input;
    input.map = "bench";
    input.robot_id = "robot-1";
    input.seq = static_cast<int64_t>(k);
    input.stamp = scans[k]->stamp;
    input.T_odom_robot = odometry[k];
    input.scan_ranges = scans[k]->scan.ranges;
    input.scan_angle_min = scans[k]->scan.angle_min;
    input.scan_angle_increment = scans[k]->scan.angle_increment;
    const auto step = std::chrono::steady_clock::now();
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, options);
    if (!prepared.ok()) {
      std::fprintf(stderr, "keyframe %zu: %s\n", k, prepared.status().ToString().c_str());
      std::exit(1);
    }
    absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
    if (!computed.ok()) {
      std::fprintf(stderr, "keyframe %zu: %s\n", k, computed.status().ToString().c_str());
      std::exit(1);
    }
    if (computed->edit.closure && computed->edit.closure->state == ClosureState::kAccepted) {
      ++result.closures;
    }
    state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    result.step_ms.push_back(MsSince(step));
    ++result.keyframes;
    if (k % 200 == 0) std::fprintf(stderr, "  %s: keyframe %zu of %zu\n", name, k, scans.size());
  }
  result.total_ms = MsSince(start);
  return result;
}

// One FuseScanOdometry per consecutive pair, as the engine calls it, from
// the 6 %/m model's sigmas at 0.5 m (3 cm, 0.03 rad); `fused` counts the
// pairs whose registration was fused.
std::vector<double> FusionTimes(const std::vector<const CarmenScan*>& scans,
                                const std::vector<Pose2>& odometry, int& fused) {
  std::vector<double> ms;
  const ScanOdometryOptions options;
  fused = 0;
  for (size_t k = 1; k < scans.size(); ++k) {
    const LaserPoints previous =
        ScanToPoints(scans[k - 1]->scan.angle_min, scans[k - 1]->scan.angle_increment,
                     scans[k - 1]->scan.ranges);
    const LaserPoints current = ScanToPoints(scans[k]->scan.angle_min,
                                             scans[k]->scan.angle_increment, scans[k]->scan.ranges);
    MotionEstimate motion;
    motion.T_prev_robot = Between(odometry[k - 1], odometry[k]);
    motion.covariance = Eigen::Vector3d(9e-4, 9e-4, 9e-4).asDiagonal();
    const auto start = std::chrono::steady_clock::now();
    const ScanOdometryResult result = FuseScanOdometry(previous, current, motion, options);
    ms.push_back(MsSince(start));
    fused += result.fused.has_value();
  }
  return ms;
}

nlohmann::ordered_json ResultJson(const Result& r) {
  return {{"keyframes", r.keyframes},
          {"closures_accepted", r.closures},
          {"per_keyframe_ms", PercentilesJson(r.step_ms)},
          {"total_ms", JsonNumber(r.total_ms)},
          {"mean_ms", JsonNumber(r.keyframes > 0 ? r.total_ms / r.keyframes : 0.0)}};
}

int Main(int argc, char** argv) {
  std::string log_name = "intel";
  OdometryDriftOptions drift;
  CLI::App app(
      "The engine's keyframe step on a real CARMEN log, with scan-registered odometry edges and "
      "with the odometry alone",
      "laser_keyframe_bench");
  app.add_option("--log", log_name, "CARMEN log under LOOPMAP_DATA/laser/carmen")
      ->check(CLI::IsMember({"intel", "aces", "freiburg-079"}))
      ->capture_default_str();
  app.add_option("--drift", drift.level, "odometry drift level (0 = as logged)")
      ->capture_default_str();
  app.add_option("--seed", drift.seed, "seed of the odometry drift")
      ->check(AtLeast(0))
      ->capture_default_str();
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return *exit_code;
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath(absl::StrFormat("laser/carmen/%s-corrected.log.gz", log_name));
  if (!path.ok()) {
    std::fprintf(stderr, "laser_keyframe_bench: %s\n", path.status().ToString().c_str());
    return 1;
  }
  absl::StatusOr<CarmenLog> log = ReadCarmenLog(*path);
  if (!log.ok()) {
    std::fprintf(stderr, "laser_keyframe_bench: %s\n", log.status().ToString().c_str());
    return 1;
  }
  std::vector<Pose2> all;
  for (const CarmenScan& scan : log->scans) all.push_back(scan.T_odom_robot);
  std::vector<const CarmenScan*> scans;
  std::vector<Pose2> odometry;
  for (size_t i : SelectKeyframes(all)) {
    scans.push_back(&log->scans[i]);
    odometry.push_back(log->scans[i].T_odom_robot);
  }
  absl::StatusOr<std::vector<Pose2>> drifted = DriftOdometry(odometry, drift);
  if (!drifted.ok()) {
    std::fprintf(stderr, "%s\n", drifted.status().ToString().c_str());
    return 2;
  }
  // Before scan-registered edges: the odometry alone, the query's variance
  // gate at 1.0. Then each change on its own, then the default.
  EngineOptions before;
  before.scan_odometry.enabled = false;
  before.laser.gate_variance_scale = 1.0;
  before.laser.gate_on_both_variances = false;
  EngineOptions scan_odometry = before;
  scan_odometry.scan_odometry.enabled = true;
  EngineOptions wider = scan_odometry;
  wider.laser.gate_variance_scale = 1.5;
  const EngineOptions now;
  const Result baseline = Stream(scans, *drifted, before, "before");
  const Result fused = Stream(scans, *drifted, scan_odometry, "+ scan odometry");
  const Result gate = Stream(scans, *drifted, wider, "+ gate 1.5");
  const Result pair = Stream(scans, *drifted, now, "+ both variances (default)");
  int fused_pairs = 0;
  const std::vector<double> fusion = FusionTimes(scans, *drifted, fused_pairs);
  const nlohmann::ordered_json out = {
      {"log", log_name},
      {"drift", JsonNumber(drift.level)},
      {"seed", static_cast<int>(drift.seed)},
      {"before", ResultJson(baseline)},
      {"scan_odometry", ResultJson(fused)},
      {"scan_odometry_gate_1_5", ResultJson(gate)},
      {"default", ResultJson(pair)},
      {"fuse_scan_odometry_ms", PercentilesJson(fusion)},
      {"fused_pairs", fused_pairs},
      {"pairs", static_cast<int>(fusion.size())},
      {"default_over_before",
       JsonNumber(baseline.total_ms > 0 ? pair.total_ms / baseline.total_ms : 0.0)}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) { return loopmap::Main(argc, argv); }
