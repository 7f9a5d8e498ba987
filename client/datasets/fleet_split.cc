#include "client/datasets/fleet_split.h"

#include <algorithm>
#include <random>

#include "absl/strings/str_format.h"

namespace loopmap {

absl::StatusOr<std::vector<SessionRange>> SplitIntoSessions(size_t keyframes,
                                                            const FleetSplitOptions& options) {
  if (options.sessions < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("sessions must be at least 1, got %d", options.sessions));
  }
  const size_t n = static_cast<size_t>(options.sessions);
  const size_t min_keyframes =
      options.min_keyframes > 0 ? options.min_keyframes : std::max<size_t>(2, keyframes / n / 4);
  if (keyframes < n * min_keyframes) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "sessions: %d sessions of at least %d keyframes need %d keyframes, the run has %d",
        options.sessions, min_keyframes, n * min_keyframes, keyframes));
  }
  std::mt19937_64 engine(options.seed);
  std::vector<SessionRange> sessions;
  size_t begin = 0;
  for (size_t k = 0; k + 1 < n; ++k) {
    // The cut leaves this session and every later one at least min_keyframes.
    const size_t lowest = begin + min_keyframes;
    const size_t highest = keyframes - (n - 1 - k) * min_keyframes;
    const size_t cut = lowest + static_cast<size_t>(engine() % (highest - lowest + 1));
    sessions.push_back({begin, cut});
    begin = cut;
  }
  sessions.push_back({begin, keyframes});
  return sessions;
}

std::vector<Pose2> ReZeroedOdometry(const std::vector<Pose2>& T_odom_robot, SessionRange range) {
  std::vector<Pose2> out;
  if (range.begin >= range.end || range.end > T_odom_robot.size()) return out;
  const Pose2 T_first_odom = Inverse(T_odom_robot[range.begin]);
  out.reserve(range.end - range.begin);
  for (size_t k = range.begin; k < range.end; ++k) {
    out.push_back(Compose(T_first_odom, T_odom_robot[k]));
  }
  return out;
}

}  // namespace loopmap
