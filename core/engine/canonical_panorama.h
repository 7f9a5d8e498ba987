// Canonical panoramas: a Haar signature is not shift-invariant, and a robot
// revisiting a place at another heading sees its panorama circularly shifted
// (core/panorama.h). Rolling every panorama so that a column always looks in
// the same WORLD direction, using the robot's estimated heading, makes the
// same place produce the same signature whatever the heading.
//
// Measured on the simulated "loop" world (87 keyframes, 38 true revisits):
// raw panoramas put the true place first for 5 of 38 revisits; rolled by
// the estimated heading, 34-38 of 38 (see the issue note).
#ifndef LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_
#define LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_

#include "opencv2/core/mat.hpp"

namespace loopmap {

// The panorama as seen by a robot at heading 0 at the same position: column
// u then sees world bearing pi - 2*pi*(u + 0.5)/W.
cv::Mat RollPanoramaToWorld(const cv::Mat& panorama, double theta_world_robot);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_CANONICAL_PANORAMA_H_
