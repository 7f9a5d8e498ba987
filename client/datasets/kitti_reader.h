// Readers for the KITTI odometry benchmark's text files
// (LOOPMAP_DATA/kitti, see its README.txt files): the ground-truth poses, the
// per-frame timestamps, the SSC loop-pair lists, and the revisit ground truth
// derived from the poses.
//
// Poses (poses/NN.txt): one line per frame, 12 numbers = the row-major 3x4
// [R | t] of T_world_camera, the left camera of frame k in the camera frame of
// frame 0 (camera axes: x right, y down, z forward). The planar projection
// onto the ground plane (the camera's x-z plane) uses core/types.h
// conventions with x forward and y left:
//     planar x = t_z,   planar y = -t_x,
//     heading  = atan2(-R_02, R_22)   (the camera's z axis seen from above),
// so frame 0 sits at the origin with heading 0 and a left turn is a positive
// heading. The height (t_y) and roll / pitch are dropped: the loop pairs are
// judged on the ground plane, as the 2-D pipeline sees them.
//
// A pose line is rejected unless it has exactly 12 finite numbers and R is a
// rotation: max |R^T R - I| <= kKittiRotationTolerance and det R > 0. The
// files print 7 significant digits, so a real rotation is orthonormal to
// ~1e-6; the tolerance is 1e-4.
//
// Errors: NOT_FOUND for a missing file, UNAVAILABLE for read failures,
// INVALID_ARGUMENT naming the file, 1-based line and field, and for a file
// with no frames.
//
// Thread-safety: reentrant; values are plain data.
#ifndef LOOPMAP_CLIENT_DATASETS_KITTI_READER_H_
#define LOOPMAP_CLIENT_DATASETS_KITTI_READER_H_

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

inline constexpr double kKittiRotationTolerance = 1e-4;

// A rigid 3-D transform T_a_b: p_a = R p_b + t, R row-major.
struct KittiPose {
  std::array<double, 9> R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> t = {0, 0, 0};
};

// T_a_c = T_a_b * T_b_c.
KittiPose ComposeKitti(const KittiPose& T_a_b, const KittiPose& T_b_c);

// The planar projection above of a camera-axes pose.
Pose2 PlanarPoseOfCamera(const KittiPose& T_world_camera);

// The calibration "Tr" (Velodyne -> left camera, T_camera_velodyne) of KITTI
// odometry sequences 04-10 (their calib.txt; 00-02 and 03 differ by a few cm).
// The Velodyne sits 0.33 m behind and 0.07 m above the camera.
inline constexpr KittiPose kKittiT_camera_velodyne_04_10 = {
    {-1.857739385241e-03, -9.999659513510e-01, -8.039975204516e-03,  //
     -6.481465826011e-03, 8.051860151134e-03, -9.999466081774e-01,   //
     9.999773098287e-01, -1.805528627661e-03, -6.496203536139e-03},
    {-4.784029760483e-03, -7.337429464231e-02, -3.339968064433e-01}};

// The planar pose of the Velodyne (axes x forward, y left, z up) in the planar
// robot frame of its camera: x = t_z, y = -t_x, heading from the Velodyne's x
// axis (R's first column) seen from above. For 04-10: (-0.334, 0.005, 0.002).
Pose2 PlanarCameraFromVelodyne(const KittiPose& T_camera_velodyne);

struct KittiPoses {
  std::vector<KittiPose> T_world_camera;  // Frame k at index k.
  std::vector<Pose2> T_world_robot;       // Their planar projections.
};

absl::StatusOr<KittiPoses> ReadKittiPoses(const std::filesystem::path& path);
// Parses a whole file held in memory; `name` stands for the file in messages.
absl::StatusOr<KittiPoses> ParseKittiPoses(const std::string& text, const std::string& name);

// times.txt: one finite, non-decreasing timestamp (seconds) per line.
absl::StatusOr<std::vector<double>> ReadKittiTimes(const std::filesystem::path& path);
absl::StatusOr<std::vector<double>> ParseKittiTimes(const std::string& text,
                                                    const std::string& name);

// One row of an SSC pair list (pairs/neg_N/SS.txt): "frame_i frame_j label",
// label 1 = same place, 0 = different place. Frames are non-negative.
struct KittiPair {
  int64_t frame_i = 0;
  int64_t frame_j = 0;
  bool same_place = false;
};

absl::StatusOr<std::vector<KittiPair>> ReadKittiPairs(const std::filesystem::path& path);
absl::StatusOr<std::vector<KittiPair>> ParseKittiPairs(const std::string& text,
                                                       const std::string& name);

// Revisit ground truth from the poses: frame i revisits frame j < i when their
// planar distance is < max_distance_m and i - j > min_frame_gap (so the
// neighbours a car passes at 10 Hz are not revisits).
struct KittiRevisitOptions {
  // Defaults 3 m and 50 frames (5 s at 10 Hz): the rule the SSC pair lists
  // follow (measured over all 12 lists: positives <= 3.000 m apart on the
  // ground plane with gaps >= 51, negatives >= 20 m), so every SSC positive is
  // a revisit here. A larger distance admits revisits from the far side of a
  // junction; caveat of any gap: a car standing still for longer than it
  // counts as revisiting itself.
  double max_distance_m = 3.0;
  int64_t min_frame_gap = 50;

  // INVALID_ARGUMENT unless max_distance_m is finite and > 0 and
  // min_frame_gap >= 0.
  absl::Status Validate() const;
};

struct KittiRevisit {
  int64_t query = 0;  // The later frame i.
  int64_t match = 0;  // Its nearest qualifying earlier frame j.
  double distance_m = 0.0;
};

// For every frame with a revisit, the nearest qualifying earlier frame, in
// query order. O(n^2) over the frames (4541 frames: ~10 M distance checks).
absl::StatusOr<std::vector<KittiRevisit>> FindKittiRevisits(
    const std::vector<Pose2>& T_world_robot, const KittiRevisitOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_KITTI_READER_H_
