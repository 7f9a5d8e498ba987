#include "client/datasets/carmen_reader.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <system_error>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "base/status_macros.h"
#include "client/datasets/text_fields.h"

namespace loopmap {
namespace {

using datasets_internal::Number;
using datasets_internal::Where;

struct OdomSample {
  double stamp = 0.0;
  Pose2 pose;
};

absl::StatusOr<Pose2> PoseAt(const std::vector<absl::string_view>& t, size_t i,
                             const std::string& name, int64_t line, absl::string_view what) {
  Pose2 p;
  LM_ASSIGN_OR_RETURN(p.x, Number(t[i], name, line, absl::StrCat(what, " x")));
  LM_ASSIGN_OR_RETURN(p.y, Number(t[i + 1], name, line, absl::StrCat(what, " y")));
  LM_ASSIGN_OR_RETURN(double theta, Number(t[i + 2], name, line, absl::StrCat(what, " theta")));
  p.theta = WrapAngle(theta);
  return p;
}

absl::StatusOr<OdomSample> ParseOdom(const std::vector<absl::string_view>& t,
                                     const std::string& name, int64_t line) {
  // ODOM x y theta tv rv accel timestamp [host logger_timestamp]
  if (t.size() < 8) {
    return absl::InvalidArgumentError(
        absl::StrCat(Where(name, line), ": ODOM has ", t.size() - 1, " fields, expected >= 7"));
  }
  OdomSample s;
  LM_ASSIGN_OR_RETURN(s.pose, PoseAt(t, 1, name, line, "ODOM"));
  LM_ASSIGN_OR_RETURN(s.stamp, Number(t[7], name, line, "ODOM timestamp"));
  return s;
}

absl::StatusOr<CarmenScan> ParseFlaser(const std::vector<absl::string_view>& t,
                                       const std::string& name, int64_t line,
                                       const CarmenReaderOptions& options) {
  int64_t n = 0;
  if (t.size() < 2 || !absl::SimpleAtoi(t[1], &n) || n < 2 || n > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat(Where(name, line), ": FLASER beam count is missing or not in [2, 100000]"));
  }
  // FLASER n r_1..r_n x y theta odom_x odom_y odom_theta timestamp [host logger_timestamp]
  const size_t needed = 2 + static_cast<size_t>(n) + 7;
  if (t.size() < needed) {
    return absl::InvalidArgumentError(absl::StrCat(Where(name, line), ": FLASER with ", n,
                                                   " beams has ", t.size() - 1,
                                                   " fields, expected >= ", needed - 1));
  }
  CarmenScan scan;
  scan.line = line;
  scan.scan.angle_min = -std::numbers::pi / 2.0;
  scan.scan.angle_increment = std::numbers::pi / static_cast<double>(n - n % 2);
  scan.scan.ranges.resize(n);
  for (int64_t i = 0; i < n; ++i) {
    LM_ASSIGN_OR_RETURN(double r, Number(t[2 + i], name, line, absl::StrCat("FLASER range ", i)));
    scan.scan.ranges[i] = (r > 0.0 && r < options.max_valid_range_m) ? static_cast<float>(r) : 0.f;
  }
  LM_ASSIGN_OR_RETURN(scan.T_world_robot, PoseAt(t, 2 + n, name, line, "FLASER"));
  LM_ASSIGN_OR_RETURN(scan.stamp, Number(t[2 + n + 6], name, line, "FLASER timestamp"));
  return scan;
}

Pose2 Interpolate(const std::vector<OdomSample>& odom, double stamp) {
  auto it = std::lower_bound(odom.begin(), odom.end(), stamp,
                             [](const OdomSample& s, double t) { return s.stamp < t; });
  if (it == odom.begin()) return odom.front().pose;
  if (it == odom.end()) return odom.back().pose;
  if (it->stamp == stamp) return it->pose;
  const OdomSample& a = *(it - 1);
  const OdomSample& b = *it;
  const double w = (stamp - a.stamp) / (b.stamp - a.stamp);
  return {a.pose.x + w * (b.pose.x - a.pose.x), a.pose.y + w * (b.pose.y - a.pose.y),
          WrapAngle(a.pose.theta + w * WrapAngle(b.pose.theta - a.pose.theta))};
}

}  // namespace

absl::Status CarmenReaderOptions::Validate() const {
  if (!(std::isfinite(max_valid_range_m) && max_valid_range_m > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "CarmenReaderOptions.max_valid_range_m must be finite and > 0, got ", max_valid_range_m));
  }
  return absl::OkStatus();
}

absl::StatusOr<CarmenLog> ParseCarmenLog(const std::string& text, const std::string& name,
                                         const CarmenReaderOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  CarmenLog log;
  std::vector<OdomSample> odom;
  // For each scan, how many ODOM messages came before it in the file.
  std::vector<size_t> odom_before;
  int64_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (line.empty() || line.front() == '#') continue;
    const std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty()) continue;
    if (tokens[0] == "ODOM") {
      LM_ASSIGN_OR_RETURN(OdomSample s, ParseOdom(tokens, name, line_number));
      odom.push_back(s);
    } else if (tokens[0] == "FLASER") {
      LM_ASSIGN_OR_RETURN(CarmenScan s, ParseFlaser(tokens, name, line_number, options));
      log.scans.push_back(std::move(s));
      odom_before.push_back(odom.size());
    }
  }
  if (log.scans.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": no FLASER message"));
  }
  if (odom.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": no ODOM message, so the scan at line ",
                                                   log.scans.front().line, " has no odometry"));
  }
  log.odom_messages = static_cast<int64_t>(odom.size());
  // Two scans with one stamp: the stamps are too coarse to order messages by.
  absl::flat_hash_map<double, int64_t> first_line_of_stamp;
  const CarmenScan* repeated = nullptr;  // The first scan whose stamp an earlier one has.
  int64_t repeated_first_line = 0;
  for (const CarmenScan& s : log.scans) {
    auto [it, inserted] = first_line_of_stamp.try_emplace(s.stamp, s.line);
    if (inserted || repeated != nullptr) continue;
    repeated = &s;
    repeated_first_line = it->second;
  }
  if (repeated != nullptr) {
    log.pairing = CarmenOdometryPairing::kLastBeforeInFile;
    log.warning = absl::StrFormat(
        "%s: the scans at lines %d and %d share the stamp %.6f (%d distinct stamps for %d "
        "scans): the stamps are too coarse to interpolate odometry by, so each scan takes the "
        "last ODOM message before it in the file",
        name, repeated_first_line, repeated->line, repeated->stamp, first_line_of_stamp.size(),
        log.scans.size());
  }
  if (log.pairing == CarmenOdometryPairing::kLastBeforeInFile) {
    for (size_t i = 0; i < log.scans.size(); ++i) {
      log.scans[i].T_odom_robot = odom[odom_before[i] == 0 ? 0 : odom_before[i] - 1].pose;
    }
    return log;
  }
  std::stable_sort(odom.begin(), odom.end(),
                   [](const OdomSample& a, const OdomSample& b) { return a.stamp < b.stamp; });
  for (CarmenScan& s : log.scans) s.T_odom_robot = Interpolate(odom, s.stamp);
  return log;
}

absl::StatusOr<CarmenLog> ReadCarmenLog(const std::filesystem::path& path,
                                        const CarmenReaderOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("CARMEN log ", path.string(), " not found"));
  }
  gzFile file = gzopen(path.c_str(), "rb");  // Reads plain files transparently.
  if (file == nullptr) {
    return absl::UnavailableError(absl::StrCat("cannot open CARMEN log ", path.string()));
  }
  std::string text;
  char buffer[1 << 16];
  int got = 0;
  while ((got = gzread(file, buffer, sizeof(buffer))) > 0) text.append(buffer, got);
  int err = Z_OK;
  const char* message = gzerror(file, &err);
  const bool failed = got < 0 || (err != Z_OK && err != Z_STREAM_END);
  const std::string why = failed ? std::string(message) : std::string();
  gzclose(file);
  if (failed) {
    return absl::UnavailableError(
        absl::StrCat("reading CARMEN log ", path.string(), " failed: ", why));
  }
  return ParseCarmenLog(text, path.string(), options);
}

}  // namespace loopmap
