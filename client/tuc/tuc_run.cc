#include "client/tuc/tuc_run.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"

namespace loopmap {
namespace {

absl::Status LineError(const std::filesystem::path& path, int line, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrFormat("%s:%d: %s", path.string(), line, what));
}

struct Odom {
  double t, vx, vy, omega;
};
struct Loop {
  double t1, t2, score;
};

}  // namespace

std::optional<Pose2> TucGroundTruth::At(double time) const {
  if (t.empty() || time < t.front() || time > t.back()) return std::nullopt;
  const auto it = std::lower_bound(t.begin(), t.end(), time);
  const size_t j = static_cast<size_t>(it - t.begin());
  if (j == 0) return pose.front();
  const double a = (time - t[j - 1]) / std::max(1e-9, t[j] - t[j - 1]);
  const Pose2& p0 = pose[j - 1];
  const Pose2& p1 = pose[j];
  return Pose2{p0.x + a * (p1.x - p0.x), p0.y + a * (p1.y - p0.y),
               WrapAngle(p0.theta + a * WrapAngle(p1.theta - p0.theta))};
}

absl::StatusOr<TucGroundTruth> ReadTucGroundTruth(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrFormat("cannot open %s", path.string()));
  // point2 and angle lines share time stamps; join them.
  std::vector<std::pair<double, std::pair<double, double>>> points;
  std::vector<std::pair<double, double>> angles;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string kind;
    double t = 0, a = 0, b = 0;
    if (!(fields >> kind)) continue;
    if (kind == "point2") {
      if (!(fields >> t >> a >> b)) return LineError(path, number, "point2 needs t x y");
      points.push_back({t, {a, b}});
    } else if (kind == "angle") {
      if (!(fields >> t >> a)) return LineError(path, number, "angle needs t yaw");
      angles.push_back({t, a});
    }
  }
  TucGroundTruth truth;
  size_t k = 0;
  for (const auto& [t, xy] : points) {
    while (k + 1 < angles.size() && angles[k + 1].first <= t + 1e-6) ++k;
    const double yaw = angles.empty() ? 0.0 : angles[k].second;
    truth.t.push_back(t);
    truth.pose.push_back({xy.first, xy.second, yaw});
  }
  return truth;
}

absl::StatusOr<TucRun> ReadTucRun(const std::filesystem::path& input,
                                  const std::filesystem::path& ground_truth,
                                  const TucOptions& options) {
  std::ifstream in(input);
  if (!in) return absl::NotFoundError(absl::StrFormat("cannot open %s", input.string()));
  std::vector<Odom> odometry;
  std::vector<Loop> loops;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string kind;
    if (!(fields >> kind)) continue;
    if (kind == "odom2") {
      Odom o{};
      if (!(fields >> o.t >> o.vx >> o.vy >> o.omega) || !std::isfinite(o.t) ||
          !std::isfinite(o.vx) || !std::isfinite(o.vy) || !std::isfinite(o.omega)) {
        return LineError(input, number, "odom2 needs finite t vx vy omega");
      }
      if (!odometry.empty() && o.t < odometry.back().t) {
        return LineError(input, number, "odom2 time goes backwards");
      }
      odometry.push_back(o);
    } else if (kind == "loop") {
      Loop l{};
      if (!(fields >> l.t1 >> l.t2 >> l.score)) {
        return LineError(input, number, "loop needs t1 t2 score");
      }
      loops.push_back(l);
    } else {
      return LineError(input, number, absl::StrFormat("unknown record \"%s\"", kind));
    }
  }
  std::optional<TucGroundTruth> truth;
  if (!ground_truth.empty()) {
    LM_ASSIGN_OR_RETURN(truth, ReadTucGroundTruth(ground_truth));
  }

  TucRun run;
  run.candidates_read = static_cast<int>(loops.size());
  // Integrate velocities (robot frame) into an odometry pose; keyframes by
  // motion or time since the last one.
  Pose2 odom;
  Pose2 last_key;
  double last_key_time = -1e18;
  for (size_t i = 0; i < odometry.size(); ++i) {
    if (i > 0) {
      const double dt = odometry[i].t - odometry[i - 1].t;
      const Odom& o = odometry[i - 1];
      odom = Compose(odom, {o.vx * dt, o.vy * dt, o.omega * dt});
    }
    const Pose2 motion = Between(last_key, odom);
    const bool first = run.keyframes.empty();
    if (first || std::hypot(motion.x, motion.y) >= options.keyframe_spacing_m ||
        std::abs(motion.theta) >= options.keyframe_rotation_rad ||
        odometry[i].t - last_key_time >= options.keyframe_max_interval_s) {
      TucKeyframe keyframe;
      keyframe.seq = static_cast<int64_t>(run.keyframes.size());
      keyframe.stamp = odometry[i].t;
      keyframe.T_odom_robot = odom;
      if (truth) keyframe.ground_truth = truth->At(keyframe.stamp);
      run.keyframes.push_back(std::move(keyframe));
      last_key = odom;
      last_key_time = odometry[i].t;
    }
  }
  if (run.keyframes.empty()) return absl::InvalidArgumentError("no odometry in " + input.string());
  std::vector<double> stamps;
  for (const TucKeyframe& keyframe : run.keyframes) stamps.push_back(keyframe.stamp);
  auto nearest = [&](double t) {
    const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
    size_t j = static_cast<size_t>(it - stamps.begin());
    if (j == stamps.size()) return j - 1;
    if (j > 0 && t - stamps[j - 1] < stamps[j] - t) --j;
    return j;
  };
  for (const Loop& loop : loops) {
    if (loop.score < options.min_score) continue;
    const double later = std::max(loop.t1, loop.t2), earlier = std::min(loop.t1, loop.t2);
    // Sent with the keyframe nearest the later time: the candidate claims the
    // robot is back where it was, and between a keyframe and the candidate's
    // time it moves less than one keyframe spacing (well inside the sigma).
    const size_t query = nearest(later);
    const size_t matched = nearest(earlier);
    if (matched >= query) continue;  // Both times fall into the same keyframe.
    run.keyframes[query].candidates.push_back({stamps[matched], earlier, later, loop.score});
    ++run.candidates_sent;
  }
  return run;
}

}  // namespace loopmap
