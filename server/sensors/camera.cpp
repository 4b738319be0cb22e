#include "sensors/camera.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace flatland::sensors {

Status PinholeCamera::validate() const {
  if (width <= 0 || height <= 0) {
    return invalidArgument("camera size must be positive, got " + std::to_string(width) + "x" +
                           std::to_string(height));
  }
  for (double v : {fx, fy, cx, cy}) {
    if (!std::isfinite(v)) return invalidArgument("camera intrinsics must be finite");
  }
  if (fx <= 0 || fy <= 0) {
    return invalidArgument("focal lengths must be positive, got fx=" + std::to_string(fx) +
                           " fy=" + std::to_string(fy));
  }
  if (cx < 0 || cy < 0 || cx > width || cy > height) {
    return invalidArgument("principal point (" + std::to_string(cx) + ", " + std::to_string(cy) +
                           ") is outside the image");
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) return invalidArgument("distortion coefficients must be finite");
  }
  return okStatus();
}

std::optional<double> nearestGroundSeenM(const PinholeCamera& camera, const Pose& T_B_C) {
  // The ground the camera sees is the plane's cut through its view frustum, a convex region:
  // its point nearest the base is on its border, the ground under the image's border pixels,
  // unless the base itself is inside.
  const Eigen::Vector3d o_B = T_B_C.translation();
  if (o_B.z() <= 0) return std::nullopt;
  const Eigen::Vector3d base_C = T_B_C.inverse() * Eigen::Vector3d::Zero();
  const double right = camera.width - 0.5, bottom = camera.height - 0.5;
  if (base_C.z() > 0) {
    const Eigen::Vector2d base_px = camera.project(base_C);
    if (base_px.x() >= -0.5 && base_px.y() >= -0.5 && base_px.x() <= right && base_px.y() <= bottom)
      return 0.0;
  }
  std::optional<double> nearest;
  auto consider = [&](double u, double v) {
    const Eigen::Vector3d d_B = T_B_C.rotation() * camera.backProject(u, v, 1.0);
    if (d_B.z() >= 0) return;  // at or above the horizon
    const Eigen::Vector3d p_B = o_B - (o_B.z() / d_B.z()) * d_B;
    const double distance_m = p_B.head<2>().norm();
    nearest = std::min(nearest.value_or(distance_m), distance_m);
  };
  for (int u = 0; u <= camera.width; ++u) {
    consider(u - 0.5, -0.5);
    consider(u - 0.5, bottom);
  }
  for (int v = 0; v <= camera.height; ++v) {
    consider(-0.5, v - 0.5);
    consider(right, v - 0.5);
  }
  return nearest;
}

}  // namespace flatland::sensors
