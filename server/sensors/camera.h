// Pinhole camera model in the OpenCV convention (x right, y down, z forward; pixels (u, v)
// with (0, 0) the centre of the top-left pixel). Lengths in metres, focal lengths in pixels.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/pose.h"
#include "core/status.h"

namespace flatland::sensors {

struct PinholeCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  // Radial-tangential k1 k2 p1 p2 [k3] of the raw images; empty when the images are
  // rectified or undistorted.
  std::vector<double> distortion;

  Eigen::Vector2d project(const Eigen::Vector3d& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
  // The point at depth `depth_m` (along z) seen at pixel (u, v).
  Eigen::Vector3d backProject(double u, double v, double depth_m) const {
    return {(u - cx) / fx * depth_m, (v - cy) / fy * depth_m, depth_m};
  }
  // InvalidArgument naming the bad intrinsic (non-positive size or focal length, centre
  // outside the image, non-finite values).
  Status validate() const;
};

// How far from the robot base the nearest ground its camera sees is (horizontally, on the
// base's z = 0 plane, mounted at `T_B_C`): the ground nearer than this is hidden by the
// robot until it has seen it from further away. 0 when the camera sees the ground under the
// base; none when it sees no ground at all.
std::optional<double> nearestGroundSeenM(const PinholeCamera& camera, const Pose& T_B_C);

}  // namespace flatland::sensors
