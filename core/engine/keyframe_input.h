// KeyframeInput: one keyframe as the engine sees it, independent of the wire
// format; PreparedKeyframe: the same after validation and feature extraction.
//
// Preparation depends only on the input, never on the map, so the server runs
// it on the receiving thread, in parallel across streams, before the map's
// single writer sees the keyframe.
#ifndef LOOPMAP_CORE_ENGINE_KEYFRAME_INPUT_H_
#define LOOPMAP_CORE_ENGINE_KEYFRAME_INPUT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/appearance/haar_signature.h"
#include "core/appearance/laser/scan_context.h"
#include "core/detection/proposed_loop.h"
#include "core/types.h"
#include "core/verification/image_features.h"
#include "core/verification/laser/icp2d.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

// An absolute position (GPS or similar) in the map frame, with its 1-sigma.
struct PositionPrior {
  double x = 0.0;
  double y = 0.0;
  double sigma_m = 0.0;
};

struct KeyframeInput {
  std::string map;
  std::string robot_id;
  int64_t seq = 0;
  double stamp = 0.0;
  Pose2 T_odom_robot;                       // Raw odometry pose.
  std::vector<double> odometry_covariance;  // Empty or 9 values, row-major.
  std::string image;                        // Encoded JPEG/PNG, may be empty.
  bool panoramic = false;
  std::vector<float> depth;        // Per image column, may be empty.
  std::vector<float> scan_ranges;  // 2-D laser, may be empty.
  double scan_angle_min = 0.0;
  double scan_angle_increment = 0.0;
  std::vector<double> frontier_headings;
  std::string raw_descriptor;  // Stored as is.
  std::vector<ProposedLoop> proposed_loops;
  std::optional<PositionPrior> position_prior;
};

// What a node is recognised and verified by, for MapState::Apply.
struct NodeDescriptors {
  std::optional<HaarSignature> signature;
  std::optional<ImageFeatures> features;
  std::optional<ScanContext> scan_context;
  std::optional<LaserPoints> scan_points;
  // A panorama's per-column depth, for metric closures (empty: none).
  std::vector<float> depth;
  // Camera (non-panoramic) image: its features join the bag of words, whose
  // vocabulary grows with them (in node order, so a restart rebuilds it).
  bool bag_of_words = false;
};

struct PreparedKeyframe {
  KeyframeInput input;
  cv::Mat image;                            // Decoded BGR; empty without an image.
  std::optional<ImageFeatures> features;    // Present iff an image was given.
  std::optional<ScanContext> scan_context;  // Present iff a scan was given.
  std::optional<LaserPoints> scan_points;
  // Set by the engine, which knows the heading a panorama is rolled by
  // (see canonical_panorama.h); moved into the map state when applied.
  std::optional<HaarSignature> signature;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_KEYFRAME_INPUT_H_
