// RGBD-ICP after Henry et al. 2010 (section III-B): the frame-to-frame motion minimising
//   alpha / |A_f| * sum (e_f / s_f)^2  +  (1 - alpha) / |A_d| * sum (((T p_s - p_t) . n_t) / s_d)^2
// over the RANSAC feature inliers A_f and dense point-to-plane correspondences A_d between a
// voxel-downsampled cloud of the previous frame and the current depth image. Dense correspondences
// are found by projecting into the current depth image (projective association, which needs no k-d
// tree for an organised cloud); pairs farther than a maximum distance, the worst fraction of the
// rest and points on depth boundaries are rejected, as Henry et al. do. Two departures, both
// measured to be more accurate: the feature error e_f is the reprojection error in pixels (Henry et
// al. use the 3D distance, which inherits the depth noise), and each term is divided by its RMS at
// the initial guess (s_f, s_d) so that alpha weighs two dimensionless costs instead of pixels
// against metres.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "core/flat_index.h"
#include "core/image.h"
#include "core/pose.h"
#include "odometry/odometry_config.h"
#include "sensors/camera.h"

namespace flatland::odometry {

// Feature correspondences: points in the previous camera frame and where they were tracked to
// in the current image (pixels).
struct FeatureMatches {
  std::vector<Eigen::Vector3d> previous_C;
  std::vector<Eigen::Vector2d> current_px;
};

struct IcpResult {
  Pose T_cur_prev;
  int dense_pairs = 0;  // dense correspondences used in the last iteration
  double dense_rms_m = 0;
};

class RgbdIcp {
 public:
  RgbdIcp(const OdometryConfig& config, const sensors::PinholeCamera& camera);

  // The previous frame's depth becomes the source cloud (voxel-downsampled here).
  void setSource(const DepthImage& previous_depth);
  // The downsampled source cloud (its camera frame), to keep and align against later again.
  const std::vector<Eigen::Vector3d>& source() const { return source_C_; }
  void setSource(std::vector<Eigen::Vector3d> source_C) { source_C_ = std::move(source_C); }
  bool hasSource() const { return !source_C_.empty(); }
  // Refines `T_cur_prev` (the initial guess) against `current_depth` and `features`.
  IcpResult align(const DepthImage& current_depth, const FeatureMatches& features, Pose T_cur_prev);

 private:
  OdometryConfig config_;
  sensors::PinholeCamera camera_;
  struct Pair {
    Eigen::Vector3d q, p, n;  // transformed source, target point, target normal
    double residual;
  };
  std::vector<Eigen::Vector3d> source_C_;
  FlatIndex voxels_;         // scratch of setSource
  std::vector<Pair> pairs_;  // scratch of align
};

}  // namespace flatland::odometry
