#include "core/verification/panorama_verifier.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "absl/strings/str_cat.h"
#include "core/panorama.h"
#include "core/types.h"

namespace loopmap {
namespace {

// Robust scale of a normal distribution from its median absolute deviation.
constexpr double kMadToSigma = 1.4826;

// One usable match and the heading change it votes for.
struct Vote {
  int match = 0;
  double heading = 0.0;
};

double Median(std::vector<double> values) {
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid);
  return 0.5 * (lower + upper);
}

struct Consensus {
  std::vector<int> votes;         // Indices into the vote list.
  std::vector<double> residuals;  // Wrapped vote - centre, same order.
};

Consensus Gather(const std::vector<Vote>& votes, double centre, double tolerance) {
  Consensus consensus;
  for (int i = 0; i < static_cast<int>(votes.size()); ++i) {
    const double r = WrapAngle(votes[i].heading - centre);
    if (std::abs(r) <= tolerance) {
      consensus.votes.push_back(i);
      consensus.residuals.push_back(r);
    }
  }
  return consensus;
}

// Inlier count and summed |residual| of a centre, without collecting them.
struct Score {
  int count = 0;
  double cost = 0.0;

  bool BetterThan(const Score& other) const {
    if (count != other.count) return count > other.count;
    return cost < other.cost;
  }
};

// a - b for a, b in (-pi, pi], wrapped: cheaper than WrapAngle in the
// O(matches^2) hypothesis loop.
double AngleDifference(double a, double b) {
  double d = a - b;
  if (d > std::numbers::pi) d -= 2.0 * std::numbers::pi;
  if (d <= -std::numbers::pi) d += 2.0 * std::numbers::pi;
  return d;
}

Score ScoreCentre(const std::vector<Vote>& votes, double centre, double tolerance) {
  Score score;
  for (const Vote& vote : votes) {
    const double r = std::abs(AngleDifference(vote.heading, centre));
    if (r <= tolerance) {
      ++score.count;
      score.cost += r;
    }
  }
  return score;
}

// The shift hypothesis with the largest consensus among 1-point hypotheses
// (ties: smallest summed residual, then earliest tried).
double BestHypothesis(const std::vector<Vote>& votes, const PanoramaVerifierOptions& options) {
  Score best;
  double best_centre = votes.front().heading;
  auto consider = [&](double centre) {
    const Score score = ScoreCentre(votes, centre, options.heading_tolerance_rad);
    if (score.BetterThan(best)) {
      best = score;
      best_centre = centre;
    }
  };
  const int n = static_cast<int>(votes.size());
  if (n <= options.max_hypotheses) {
    for (const Vote& v : votes) consider(v.heading);
  } else {
    // Plain modulo rather than uniform_int_distribution, whose output is not
    // specified by the standard: keeps results identical across libraries.
    std::mt19937_64 rng(options.seed);
    for (int h = 0; h < options.max_hypotheses; ++h) consider(votes[rng() % n].heading);
  }
  return best_centre;
}

std::string Verdict(const PanoramaVerification& r, int min_inliers) {
  return absl::StrCat(r.accepted ? "accepted: " : "rejected: ", r.inliers,
                      r.accepted ? " inliers >= " : " inliers < ", min_inliers, " (of ", r.matches,
                      " matches)");
}

}  // namespace

absl::Status PanoramaVerifierOptions::Validate() const {
  if (absl::Status s = matching.Validate(); !s.ok()) return s;
  if (!(heading_tolerance_rad > 0.0 && heading_tolerance_rad < std::numbers::pi)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PanoramaVerifierOptions.heading_tolerance_rad must be in (0, pi), got ",
                     heading_tolerance_rad));
  }
  if (!(max_row_offset_fraction >= 0.0 && max_row_offset_fraction <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PanoramaVerifierOptions.max_row_offset_fraction must be in [0, 1], got ",
                     max_row_offset_fraction));
  }
  if (max_hypotheses < 1 || min_inliers < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("PanoramaVerifierOptions.max_hypotheses and min_inliers must be >= 1, got ",
                     max_hypotheses, " and ", min_inliers));
  }
  return absl::OkStatus();
}

PanoramaVerification VerifyPanoramaPair(const ImageFeatures& query, const ImageFeatures& candidate,
                                        const PanoramaVerifierOptions& options) {
  PanoramaVerification result;
  result.heading_sigma_rad = std::numbers::pi;
  if (absl::Status s = options.Validate(); !s.ok()) {
    result.reason = absl::StrCat("rejected: ", s.message());
    return result;
  }
  if (query.image_width != candidate.image_width || query.image_height != candidate.image_height) {
    result.reason = absl::StrCat("rejected: panorama sizes differ (", query.image_width, "x",
                                 query.image_height, " vs ", candidate.image_width, "x",
                                 candidate.image_height, ")");
    return result;
  }
  absl::StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(query, candidate, options.matching);
  if (!matches.ok()) {
    result.reason = absl::StrCat("rejected: ", matches.status().message());
    return result;
  }
  result.matches = static_cast<int>(matches->size());

  const int width = query.image_width;
  const double max_row_offset = options.max_row_offset_fraction * query.image_height;
  std::vector<Vote> votes;
  votes.reserve(matches->size());
  for (int m = 0; m < result.matches; ++m) {
    const FeaturePoint& q = query.keypoints[(*matches)[m].query_index];
    const FeaturePoint& c = candidate.keypoints[(*matches)[m].candidate_index];
    if (std::abs(q.v - c.v) > max_row_offset) continue;
    votes.push_back({m, PanoramaHeadingFromShift(q.u - c.u, width)});
  }
  if (votes.empty()) {
    result.reason = Verdict(result, options.min_inliers);
    return result;
  }

  // Re-centre the best hypothesis on the median of its inliers, then take the
  // final inlier set and heading around that centre: the circular median.
  const double tolerance = options.heading_tolerance_rad;
  const double hypothesis = BestHypothesis(votes, options);
  const Consensus first = Gather(votes, hypothesis, tolerance);
  const double centre = WrapAngle(hypothesis + Median(first.residuals));
  const Consensus final_set = Gather(votes, centre, tolerance);
  if (final_set.votes.empty()) {  // Cannot happen: the median lies among inliers.
    result.reason = Verdict(result, options.min_inliers);
    return result;
  }
  const double median_residual = Median(final_set.residuals);
  std::vector<double> deviations;
  deviations.reserve(final_set.residuals.size());
  for (double r : final_set.residuals) deviations.push_back(std::abs(r - median_residual));
  const double quantisation = 2.0 * std::numbers::pi / width / std::sqrt(12.0);

  result.inliers = static_cast<int>(final_set.votes.size());
  result.heading_change_rad = WrapAngle(centre + median_residual);
  result.heading_sigma_rad = std::max(kMadToSigma * Median(deviations), quantisation);
  result.inlier_ratio = static_cast<double>(result.inliers) / result.matches;
  result.accepted = result.inliers >= options.min_inliers;
  result.inlier_matches.reserve(result.inliers);
  for (int v : final_set.votes) result.inlier_matches.push_back((*matches)[votes[v].match]);
  result.reason = Verdict(result, options.min_inliers);
  return result;
}

}  // namespace loopmap
