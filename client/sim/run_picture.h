// RenderRunPicture: a top-down picture of one closed-loop simulated run --
// the world's walls, the true path, the server's final estimate, the stretches
// driven in active validation, and every loop closure drawn between the TRUE
// positions of its two nodes (so a false closure shows as a long chord),
// coloured by its final state, with false ones crossed out. Built on
// RenderWorldMap; a legend names the colours.
//
// Thread-safety: a pure function; call it concurrently.
#ifndef LOOPMAP_CLIENT_SIM_RUN_PICTURE_H_
#define LOOPMAP_CLIENT_SIM_RUN_PICTURE_H_

#include <vector>

#include "client/sim/world.h"
#include "client/sim/world_map.h"
#include "core/types.h"
#include "opencv2/core.hpp"

namespace loopmap::sim {

enum class RunClosureState { kAccepted, kPending, kRevoked, kOther };

struct RunClosure {
  Pose2 T_world_query;    // Ground truth of the query node.
  Pose2 T_world_matched;  // ... and of the matched node.
  RunClosureState state = RunClosureState::kOther;
  bool false_closure = false;  // The two are far apart in truth.
};

struct RunPictureInput {
  std::vector<Pose2> truth;     // Per keyframe.
  std::vector<Pose2> estimate;  // The final map's poses, per keyframe.
  // Per keyframe of `truth`: true while the robot was in active validation.
  std::vector<bool> validating;
  std::vector<RunClosure> closures;
};

// Colours (BGR), also used by the legend.
inline const cv::Scalar kRunTruthBgr{60, 60, 60};
inline const cv::Scalar kRunEstimateBgr{230, 120, 0};
inline const cv::Scalar kRunValidationBgr{200, 0, 200};
inline const cv::Scalar kRunAcceptedBgr{0, 170, 0};
inline const cv::Scalar kRunPendingBgr{0, 140, 255};
inline const cv::Scalar kRunRevokedBgr{0, 0, 230};
inline const cv::Scalar kRunFalseBgr{0, 0, 0};

// 8-bit BGR image.
cv::Mat RenderRunPicture(const World& world, const RunPictureInput& input,
                         const WorldMapOptions& options = {});

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_RUN_PICTURE_H_
