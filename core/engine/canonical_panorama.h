// Canonical panoramas: a Haar signature is not shift-invariant, and a robot
// revisiting a place at another heading sees its panorama circularly shifted
// (core/panorama.h). Rolling every panorama so that a column always looks in
// the same WORLD direction, using the robot's estimated heading, makes the
// same place produce the same signature whatever the heading.
//
// On the simulated "loop" world raw panoramas seldom rank the true place
// first for a revisit, and rolled by the estimated heading they mostly do.
// No eval measures that rank on its own; the closed-loop runs that rely on
// it are tests/integration/sim_test.cc (world "loop") and
// tests/eval/sim_eval_test.cc.
#ifndef LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_
#define LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_

#include "opencv2/core/mat.hpp"

namespace loopmap {

// The panorama as seen by a robot at heading 0 at the same position: column
// u then sees world bearing pi - 2*pi*(u + 0.5)/W.
cv::Mat RollPanoramaToWorld(const cv::Mat& panorama, double theta_world_robot);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_
