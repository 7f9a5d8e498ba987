#include "client/sim/run_picture.h"

#include <string>
#include <utility>

#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

cv::Scalar ClosureColour(RunClosureState state) {
  switch (state) {
    case RunClosureState::kAccepted:
      return kRunAcceptedBgr;
    case RunClosureState::kPending:
      return kRunPendingBgr;
    case RunClosureState::kRevoked:
      return kRunRevokedBgr;
    case RunClosureState::kOther:
      break;
  }
  return {160, 160, 160};
}

// A cross of two short segments centred on p, as trajectories so they share
// RenderWorldMap's world-to-pixel mapping.
void AddCross(std::vector<MapTrajectory>& out, const Pose2& p, double half_m) {
  out.push_back({{{p.x - half_m, p.y - half_m, 0}, {p.x + half_m, p.y + half_m, 0}}, kRunFalseBgr});
  out.push_back({{{p.x - half_m, p.y + half_m, 0}, {p.x + half_m, p.y - half_m, 0}}, kRunFalseBgr});
}

}  // namespace

cv::Mat RenderRunPicture(const World& world, const RunPictureInput& input,
                         const WorldMapOptions& options) {
  // Bottom to top: closures (each with a dot at its query node), the truth,
  // the estimate, the validation stretches, the crosses on false closures.
  std::vector<MapTrajectory> layers;
  for (const RunClosure& c : input.closures) {
    layers.push_back({{c.T_world_query, c.T_world_matched}, ClosureColour(c.state)});
  }
  layers.push_back({input.truth, kRunTruthBgr});
  layers.push_back({input.estimate, kRunEstimateBgr});
  std::vector<Pose2> stretch;
  for (size_t i = 0; i <= input.truth.size(); ++i) {
    const bool on = i < input.truth.size() && i < input.validating.size() && input.validating[i];
    if (on) {
      if (stretch.empty() && i > 0) stretch.push_back(input.truth[i - 1]);
      stretch.push_back(input.truth[i]);
    } else if (!stretch.empty()) {
      layers.push_back({std::exchange(stretch, {}), kRunValidationBgr});
    }
  }
  for (const RunClosure& c : input.closures) {
    if (!c.false_closure) continue;
    AddCross(layers,
             {(c.T_world_query.x + c.T_world_matched.x) / 2,
              (c.T_world_query.y + c.T_world_matched.y) / 2, 0},
             0.3);
  }
  cv::Mat image = RenderWorldMap(world, layers, options);
  const std::pair<const char*, cv::Scalar> legend[] = {
      {"truth", kRunTruthBgr},           {"estimate", kRunEstimateBgr},
      {"validation", kRunValidationBgr}, {"accepted", kRunAcceptedBgr},
      {"pending", kRunPendingBgr},       {"revoked", kRunRevokedBgr},
      {"x false", kRunFalseBgr}};
  int x = 6;
  for (const auto& [label, colour] : legend) {
    cv::putText(image, label, {x, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv::LINE_AA);
    x += 10 + 8 * static_cast<int>(std::string(label).size());
  }
  return image;
}

}  // namespace loopmap::sim
