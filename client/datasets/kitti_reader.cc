#include "client/datasets/kitti_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "base/status_macros.h"
#include "client/datasets/text_fields.h"

namespace loopmap {
namespace {

using datasets_internal::Number;
using datasets_internal::Where;

absl::StatusOr<std::string> ReadWholeFile(const std::filesystem::path& path,
                                          absl::string_view what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("KITTI ", what, " ", path.string(), " not found"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) {
    return absl::UnavailableError(absl::StrCat("cannot open KITTI ", what, " ", path.string()));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) {
    return absl::UnavailableError(
        absl::StrCat("reading KITTI ", what, " ", path.string(), " failed"));
  }
  return text.str();
}

// The non-blank lines of `text` as (1-based line number, tokens).
template <typename F>
absl::Status ForEachLine(const std::string& text, F&& f) {
  int64_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    const std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty()) continue;
    LM_RETURN_IF_ERROR(f(line_number, tokens));
  }
  return absl::OkStatus();
}

absl::StatusOr<int64_t> Frame(absl::string_view token, const std::string& name, int64_t line,
                              absl::string_view field) {
  int64_t v = 0;
  if (!absl::SimpleAtoi(token, &v) || v < 0) {
    return absl::InvalidArgumentError(absl::StrCat(Where(name, line), ": ", field, " '", token,
                                                   "' is not a non-negative integer"));
  }
  return v;
}

// Names of the 12 fields of a pose line, row-major [R | t].
std::string PoseField(int k) {
  const int row = k / 4, col = k % 4;
  return col == 3 ? absl::StrCat("t_", std::string(1, "xyz"[row])) : absl::StrCat("R_", row, col);
}

absl::Status CheckRotation(const KittiPose& T, const std::string& name, int64_t line) {
  const auto& R = T.R;
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double dot = 0.0;  // (R^T R)_ij = column i . column j.
      for (int k = 0; k < 3; ++k) dot += R[3 * k + i] * R[3 * k + j];
      worst = std::max(worst, std::abs(dot - (i == j ? 1.0 : 0.0)));
    }
  }
  const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (worst > kKittiRotationTolerance || det <= 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat(Where(name, line), ": R is not a rotation (max |R^T R - I| = ", worst,
                     ", det = ", det, ", tolerance ", kKittiRotationTolerance, ")"));
  }
  return absl::OkStatus();
}

}  // namespace

KittiPose ComposeKitti(const KittiPose& T_a_b, const KittiPose& T_b_c) {
  KittiPose T_a_c;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double sum = 0.0;
      for (int k = 0; k < 3; ++k) sum += T_a_b.R[3 * i + k] * T_b_c.R[3 * k + j];
      T_a_c.R[3 * i + j] = sum;
    }
    double t = T_a_b.t[i];
    for (int k = 0; k < 3; ++k) t += T_a_b.R[3 * i + k] * T_b_c.t[k];
    T_a_c.t[i] = t;
  }
  return T_a_c;
}

Pose2 PlanarPoseOfCamera(const KittiPose& T_world_camera) {
  const auto& R = T_world_camera.R;
  // The camera's forward axis is R's third column (R_02, R_12, R_22).
  return {T_world_camera.t[2], -T_world_camera.t[0], WrapAngle(std::atan2(-R[2], R[8]))};
}

Pose2 PlanarCameraFromVelodyne(const KittiPose& T_camera_velodyne) {
  const auto& R = T_camera_velodyne.R;
  // The Velodyne's forward axis is R's first column (R_00, R_10, R_20).
  return {T_camera_velodyne.t[2], -T_camera_velodyne.t[0], WrapAngle(std::atan2(-R[0], R[6]))};
}

absl::StatusOr<KittiPoses> ParseKittiPoses(const std::string& text, const std::string& name) {
  KittiPoses poses;
  LM_RETURN_IF_ERROR(ForEachLine(
      text, [&](int64_t line, const std::vector<absl::string_view>& tokens) -> absl::Status {
        if (tokens.size() != 12) {
          return absl::InvalidArgumentError(absl::StrCat(Where(name, line), ": pose has ",
                                                         tokens.size(), " numbers, expected 12"));
        }
        KittiPose T;
        for (int k = 0; k < 12; ++k) {
          LM_ASSIGN_OR_RETURN(double v, Number(tokens[k], name, line, PoseField(k)));
          if (k % 4 == 3) {
            T.t[k / 4] = v;
          } else {
            T.R[3 * (k / 4) + k % 4] = v;
          }
        }
        LM_RETURN_IF_ERROR(CheckRotation(T, name, line));
        poses.T_world_camera.push_back(T);
        poses.T_world_robot.push_back(PlanarPoseOfCamera(T));
        return absl::OkStatus();
      }));
  if (poses.T_world_camera.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": no poses"));
  }
  return poses;
}

absl::StatusOr<KittiPoses> ReadKittiPoses(const std::filesystem::path& path) {
  LM_ASSIGN_OR_RETURN(std::string text, ReadWholeFile(path, "poses"));
  return ParseKittiPoses(text, path.string());
}

absl::StatusOr<std::vector<double>> ParseKittiTimes(const std::string& text,
                                                    const std::string& name) {
  std::vector<double> times;
  LM_RETURN_IF_ERROR(ForEachLine(
      text, [&](int64_t line, const std::vector<absl::string_view>& tokens) -> absl::Status {
        if (tokens.size() != 1) {
          return absl::InvalidArgumentError(
              absl::StrCat(Where(name, line), ": time has ", tokens.size(), " fields, expected 1"));
        }
        LM_ASSIGN_OR_RETURN(double t, Number(tokens[0], name, line, "time"));
        if (!times.empty() && t < times.back()) {
          return absl::InvalidArgumentError(absl::StrCat(Where(name, line), ": time ", t,
                                                         " is before the previous ", times.back()));
        }
        times.push_back(t);
        return absl::OkStatus();
      }));
  if (times.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": no times"));
  return times;
}

absl::StatusOr<std::vector<double>> ReadKittiTimes(const std::filesystem::path& path) {
  LM_ASSIGN_OR_RETURN(std::string text, ReadWholeFile(path, "times"));
  return ParseKittiTimes(text, path.string());
}

absl::StatusOr<std::vector<KittiPair>> ParseKittiPairs(const std::string& text,
                                                       const std::string& name) {
  std::vector<KittiPair> pairs;
  LM_RETURN_IF_ERROR(ForEachLine(
      text, [&](int64_t line, const std::vector<absl::string_view>& tokens) -> absl::Status {
        if (tokens.size() != 3) {
          return absl::InvalidArgumentError(
              absl::StrCat(Where(name, line), ": pair has ", tokens.size(), " fields, expected 3"));
        }
        KittiPair pair;
        LM_ASSIGN_OR_RETURN(pair.frame_i, Frame(tokens[0], name, line, "frame_i"));
        LM_ASSIGN_OR_RETURN(pair.frame_j, Frame(tokens[1], name, line, "frame_j"));
        if (tokens[2] != "0" && tokens[2] != "1") {
          return absl::InvalidArgumentError(
              absl::StrCat(Where(name, line), ": label '", tokens[2], "' is not 0 or 1"));
        }
        pair.same_place = tokens[2] == "1";
        pairs.push_back(pair);
        return absl::OkStatus();
      }));
  if (pairs.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": no pairs"));
  return pairs;
}

absl::StatusOr<std::vector<KittiPair>> ReadKittiPairs(const std::filesystem::path& path) {
  LM_ASSIGN_OR_RETURN(std::string text, ReadWholeFile(path, "pairs"));
  return ParseKittiPairs(text, path.string());
}

absl::Status KittiRevisitOptions::Validate() const {
  if (!(std::isfinite(max_distance_m) && max_distance_m > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "KittiRevisitOptions.max_distance_m must be finite and > 0, got ", max_distance_m));
  }
  if (min_frame_gap < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("KittiRevisitOptions.min_frame_gap must be >= 0, got ", min_frame_gap));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<KittiRevisit>> FindKittiRevisits(const std::vector<Pose2>& T_world_robot,
                                                            const KittiRevisitOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  std::vector<KittiRevisit> revisits;
  const auto n = static_cast<int64_t>(T_world_robot.size());
  for (int64_t i = 0; i < n; ++i) {
    KittiRevisit best{i, -1, options.max_distance_m};
    for (int64_t j = 0; j < i - options.min_frame_gap; ++j) {
      const double d = Distance(T_world_robot[i], T_world_robot[j]);
      if (d < best.distance_m) best = {i, j, d};
    }
    if (best.match >= 0) revisits.push_back(best);
  }
  return revisits;
}

}  // namespace loopmap
