#include "client/keyframe_log.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "base/status_macros.h"

namespace loopmap {
namespace {

namespace fs = std::filesystem;

constexpr std::array<absl::string_view, 11> kColumns = {"seq",        "stamp", "odom_x",  "odom_y",
                                                        "odom_theta", "image", "depth",   "scan",
                                                        "gt_x",       "gt_y",  "gt_theta"};
enum Column {
  kSeq,
  kStamp,
  kOdomX,
  kOdomY,
  kOdomTheta,
  kImage,
  kDepth,
  kScan,
  kGtX,
  kGtY,
  kGtTheta
};

absl::StatusOr<std::string> ReadWholeFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat(path.string(), ": no such file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::UnavailableError(absl::StrCat(path.string(), ": cannot open for reading"));
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) return absl::UnavailableError(absl::StrCat(path.string(), ": read failed"));
  return std::move(contents).str();
}

// Writes next to `path` and renames, so readers see the old file or the new
// one, never a prefix.
absl::Status WriteFileAtomically(const fs::path& path, absl::string_view contents) {
  const fs::path tmp = fs::path(path).concat(".tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      return absl::UnavailableError(absl::StrCat(tmp.string(), ": cannot open for writing"));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) return absl::UnavailableError(absl::StrCat(tmp.string(), ": write failed"));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("rename ", tmp.string(), " -> ", path.string(), ": ", ec.message()));
  }
  return absl::OkStatus();
}

// Shortest text that parses back to exactly `value`.
std::string FormatDouble(double value) {
  std::array<char, 32> buf;
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return std::string(buf.data(), ec == std::errc() ? end : buf.data());
}

std::string FormatFloat(float value) {
  std::array<char, 32> buf;
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return std::string(buf.data(), ec == std::errc() ? end : buf.data());
}

// Whole-token parse; rejects "", " 1", "1x", and non-finite values.
template <typename T>
bool ParseFinite(absl::string_view text, T* value) {
  if (text.empty()) return false;
  // from_chars rejects a leading '+', which people (and other tools) write.
  if (text.front() == '+') text.remove_prefix(1);
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *value);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  if constexpr (std::is_floating_point_v<T>) return std::isfinite(*value);
  return true;
}

std::string Where(const fs::path& file, int line, int column) {
  return absl::StrCat(file.string(), ":", line, ": field ", column + 1, " (", kColumns[column],
                      ")");
}

absl::Status CheckRelativePath(absl::string_view path, const std::string& where) {
  if (path.find_first_of(",\r\n") != absl::string_view::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": path \"", path, "\" contains ',' or a line break"));
  }
  if (!path.empty() && fs::path(std::string(path)).is_absolute()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": path \"", path, "\" must be relative to the log directory"));
  }
  return absl::OkStatus();
}

absl::StatusOr<KeyframeLogRow> ParseRow(const std::vector<absl::string_view>& fields,
                                        const fs::path& file, int line) {
  KeyframeLogRow row;
  if (!ParseFinite(fields[kSeq], &row.seq)) {
    return absl::InvalidArgumentError(
        absl::StrCat(Where(file, line, kSeq), ": \"", fields[kSeq], "\" is not an integer"));
  }
  auto number = [&](int column, double* out) -> absl::Status {
    if (!ParseFinite(fields[column], out)) {
      return absl::InvalidArgumentError(absl::StrCat(Where(file, line, column), ": \"",
                                                     fields[column], "\" is not a finite number"));
    }
    return absl::OkStatus();
  };
  LM_RETURN_IF_ERROR(number(kStamp, &row.stamp));
  LM_RETURN_IF_ERROR(number(kOdomX, &row.odom.x));
  LM_RETURN_IF_ERROR(number(kOdomY, &row.odom.y));
  LM_RETURN_IF_ERROR(number(kOdomTheta, &row.odom.theta));
  row.odom.theta = WrapAngle(row.odom.theta);
  for (int column : {kImage, kDepth, kScan}) {
    LM_RETURN_IF_ERROR(CheckRelativePath(fields[column], Where(file, line, column)));
  }
  row.image_path = std::string(fields[kImage]);
  row.depth_path = std::string(fields[kDepth]);
  row.scan_path = std::string(fields[kScan]);

  const int gt_present = !fields[kGtX].empty() + !fields[kGtY].empty() + !fields[kGtTheta].empty();
  if (gt_present == 3) {
    Pose2 gt;
    LM_RETURN_IF_ERROR(number(kGtX, &gt.x));
    LM_RETURN_IF_ERROR(number(kGtY, &gt.y));
    LM_RETURN_IF_ERROR(number(kGtTheta, &gt.theta));
    gt.theta = WrapAngle(gt.theta);
    row.ground_truth = gt;
  } else if (gt_present != 0) {
    const int missing = fields[kGtX].empty() ? kGtX : fields[kGtY].empty() ? kGtY : kGtTheta;
    return absl::InvalidArgumentError(absl::StrCat(
        Where(file, line, missing), ": ground truth must be all empty or all present"));
  }
  return row;
}

// Splits `text` into lines, dropping a trailing '\r' from each.
std::vector<absl::string_view> Lines(absl::string_view text) {
  std::vector<absl::string_view> lines = absl::StrSplit(text, '\n');
  for (absl::string_view& line : lines) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  }
  return lines;
}

// The space-separated tokens of a file that must hold exactly one line.
absl::StatusOr<std::vector<std::string>> ReadTokenLine(const fs::path& path) {
  LM_ASSIGN_OR_RETURN(std::string text, ReadWholeFile(path));
  std::vector<absl::string_view> lines = Lines(text);
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.size() != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(path.string(), ": expected exactly one line, found ", lines.size()));
  }
  return absl::StrSplit(lines[0], ' ', absl::SkipEmpty());
}

// Parses tokens[first..] as T; the error counts values from 1 as a person
// reading the line would.
template <typename T>
absl::StatusOr<std::vector<T>> ParseTokens(const std::vector<std::string>& tokens, size_t first,
                                           const fs::path& path) {
  std::vector<T> values;
  values.reserve(tokens.size() - std::min(first, tokens.size()));
  for (size_t i = first; i < tokens.size(); ++i) {
    T value;
    if (!ParseFinite(absl::string_view(tokens[i]), &value)) {
      return absl::InvalidArgumentError(absl::StrCat(path.string(), ":1: value ", i + 1, ": \"",
                                                     tokens[i], "\" is not a finite number"));
    }
    values.push_back(value);
  }
  return values;
}

absl::Status CheckFiniteRanges(const std::vector<float>& values, absl::string_view what,
                               const fs::path& path) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat(path.string(), ": ", what, "[", i, "] is not finite"));
    }
  }
  return absl::OkStatus();
}

std::string JoinFloats(const std::vector<float>& values) {
  return absl::StrJoin(values, " ", [](std::string* out, float v) { out->append(FormatFloat(v)); });
}

}  // namespace

absl::StatusOr<std::vector<KeyframeLogRow>> ReadKeyframeLog(const fs::path& dir) {
  const fs::path file = dir / kKeyframeLogFileName;
  LM_ASSIGN_OR_RETURN(std::string text, ReadWholeFile(file));
  const std::vector<absl::string_view> lines = Lines(text);
  if (lines.empty() || lines[0] != kKeyframeLogHeader) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), ":1: header must be exactly \"",
                                                   kKeyframeLogHeader, "\", got \"",
                                                   lines.empty() ? "" : lines[0], "\""));
  }
  std::vector<KeyframeLogRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    if (lines[i].empty()) continue;
    const std::vector<absl::string_view> fields = absl::StrSplit(lines[i], ',');
    if (fields.size() != kColumns.size()) {
      return absl::InvalidArgumentError(absl::StrCat(file.string(), ":", line, ": expected ",
                                                     kColumns.size(), " fields, found ",
                                                     fields.size()));
    }
    LM_ASSIGN_OR_RETURN(KeyframeLogRow row, ParseRow(fields, file, line));
    if (!rows.empty() && row.seq <= rows.back().seq) {
      return absl::InvalidArgumentError(absl::StrCat(Where(file, line, kSeq), ": seq ", row.seq,
                                                     " does not increase (previous ",
                                                     rows.back().seq, ")"));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

absl::Status WriteKeyframeLog(const fs::path& dir, const std::vector<KeyframeLogRow>& rows) {
  const fs::path file = dir / kKeyframeLogFileName;
  std::string out = absl::StrCat(kKeyframeLogHeader, "\n");
  for (size_t i = 0; i < rows.size(); ++i) {
    const KeyframeLogRow& row = rows[i];
    // Line numbers are those the row will have in the file, so a write error
    // reads like the read error it prevents.
    const int line = static_cast<int>(i) + 2;
    if (i > 0 && row.seq <= rows[i - 1].seq) {
      return absl::InvalidArgumentError(
          absl::StrCat(Where(file, line, kSeq), ": seq ", row.seq, " does not increase"));
    }
    const std::array<double, 4> numbers = {row.stamp, row.odom.x, row.odom.y, row.odom.theta};
    for (int k = 0; k < 4; ++k) {
      if (!std::isfinite(numbers[k])) {
        return absl::InvalidArgumentError(
            absl::StrCat(Where(file, line, kStamp + k), ": keyframe ", row.seq, " is not finite"));
      }
    }
    LM_RETURN_IF_ERROR(CheckRelativePath(row.image_path, Where(file, line, kImage)));
    LM_RETURN_IF_ERROR(CheckRelativePath(row.depth_path, Where(file, line, kDepth)));
    LM_RETURN_IF_ERROR(CheckRelativePath(row.scan_path, Where(file, line, kScan)));
    std::string gt = ",,";
    if (row.ground_truth) {
      const Pose2& g = *row.ground_truth;
      if (!std::isfinite(g.x) || !std::isfinite(g.y) || !std::isfinite(g.theta)) {
        return absl::InvalidArgumentError(absl::StrCat(Where(file, line, kGtX), ": keyframe ",
                                                       row.seq, " ground truth is not finite"));
      }
      gt = absl::StrCat(FormatDouble(g.x), ",", FormatDouble(g.y), ",", FormatDouble(g.theta));
    }
    absl::StrAppend(&out, row.seq, ",", FormatDouble(row.stamp), ",", FormatDouble(row.odom.x), ",",
                    FormatDouble(row.odom.y), ",", FormatDouble(row.odom.theta), ",",
                    row.image_path, ",", row.depth_path, ",", row.scan_path, ",", gt, "\n");
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("create directory ", dir.string(), ": ", ec.message()));
  }
  return WriteFileAtomically(file, out);
}

absl::StatusOr<std::vector<float>> ReadDepthFile(const fs::path& path) {
  LM_ASSIGN_OR_RETURN(std::vector<std::string> tokens, ReadTokenLine(path));
  if (tokens.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path.string(), ":1: depth line is empty"));
  }
  return ParseTokens<float>(tokens, 0, path);
}

absl::Status WriteDepthFile(const fs::path& path, const std::vector<float>& depth) {
  if (depth.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path.string(), ": depth is empty"));
  }
  LM_RETURN_IF_ERROR(CheckFiniteRanges(depth, "depth", path));
  return WriteFileAtomically(path, absl::StrCat(JoinFloats(depth), "\n"));
}

absl::StatusOr<LaserScan> ReadScanFile(const fs::path& path) {
  LM_ASSIGN_OR_RETURN(std::vector<std::string> tokens, ReadTokenLine(path));
  if (tokens.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(path.string(), ":1: expected angle_min angle_increment r0 r1 ..., found ",
                     tokens.size(), " values"));
  }
  LM_ASSIGN_OR_RETURN(std::vector<double> angles,
                      ParseTokens<double>({tokens[0], tokens[1]}, 0, path));
  if (angles[1] == 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat(path.string(), ":1: value 2 (angle_increment) must not be 0"));
  }
  LaserScan scan;
  scan.angle_min = angles[0];
  scan.angle_increment = angles[1];
  LM_ASSIGN_OR_RETURN(scan.ranges, ParseTokens<float>(tokens, 2, path));
  return scan;
}

absl::Status WriteScanFile(const fs::path& path, const LaserScan& scan) {
  if (!std::isfinite(scan.angle_min) || !std::isfinite(scan.angle_increment) ||
      scan.angle_increment == 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        path.string(), ": angle_min must be finite and angle_increment finite and non-zero"));
  }
  LM_RETURN_IF_ERROR(CheckFiniteRanges(scan.ranges, "ranges", path));
  std::string line =
      absl::StrCat(FormatDouble(scan.angle_min), " ", FormatDouble(scan.angle_increment));
  if (!scan.ranges.empty()) absl::StrAppend(&line, " ", JoinFloats(scan.ranges));
  return WriteFileAtomically(path, absl::StrCat(line, "\n"));
}

}  // namespace loopmap
