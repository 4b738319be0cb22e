#include "odometry/floor_alignment.h"

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "core/log.h"

namespace flatland::odometry {

namespace {

struct LevelPlane {
  Eigen::Vector3f normal;  // towards the prior up
  float offset = 0;        // n . p + offset = 0; the camera's height above it
  std::vector<uint32_t> inliers;
};

// RANSAC over hypotheses whose normal lies within max_tilt of `up` only (others are not
// scored), so that large walls cannot hide the floor.
std::optional<LevelPlane> bestLevelPlane(const std::vector<Eigen::Vector3f>& points,
                                         const Eigen::Vector3f& up, float cos_tilt, float inlier_m,
                                         int iterations, std::mt19937& rng) {
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  std::optional<LevelPlane> best;
  size_t best_count = 0;
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Vector3f& a = points[pick(rng)];
    Eigen::Vector3f n = (points[pick(rng)] - a).cross(points[pick(rng)] - a);
    if (!(n.norm() > 1e-9f)) continue;
    n.normalize();
    if (n.dot(up) < 0) n = -n;
    if (n.dot(up) < cos_tilt) continue;
    const float offset = -n.dot(a);
    size_t count = 0;
    for (const auto& p : points) count += std::abs(n.dot(p) + offset) < inlier_m ? 1 : 0;
    if (count > best_count) {
      best_count = count;
      best = LevelPlane{n, offset, {}};
    }
  }
  if (!best) return best;
  for (uint32_t i = 0; i < points.size(); ++i) {
    if (std::abs(best->normal.dot(points[i]) + best->offset) < inlier_m) best->inliers.push_back(i);
  }
  return best;
}

}  // namespace

StatusOr<Pose> alignToFloor(std::span<const Eigen::Vector3f> points_C, const Eigen::Vector3d& up_C,
                            const FloorAlignmentOptions& options) {
  constexpr size_t kMaxPoints = 20000;
  std::vector<Eigen::Vector3f> remaining;
  const size_t step = std::max<size_t>(1, points_C.size() / kMaxPoints);
  for (size_t i = 0; i < points_C.size(); i += step) {
    if (points_C[i].allFinite()) remaining.push_back(points_C[i]);
  }
  if (remaining.size() < 100)
    return failedPrecondition("floor alignment: fewer than 100 valid points");
  const Eigen::Vector3f up = up_C.normalized().cast<float>();
  const float cos_tilt = static_cast<float>(std::cos(options.max_tilt_deg * M_PI / 180));
  std::mt19937 rng(11);
  size_t largest = 0;
  std::optional<LevelPlane> floor;
  // Level planes, largest first; the floor is the lowest large one (the camera is highest
  // above it).
  for (int k = 0; k < options.candidate_planes && remaining.size() > 100; ++k) {
    auto plane = bestLevelPlane(remaining, up, cos_tilt, static_cast<float>(options.inlier_m),
                                options.iterations, rng);
    if (!plane || plane->inliers.size() < 50) break;
    largest = std::max(largest, plane->inliers.size());
    const bool big = plane->inliers.size() >= options.min_share_of_largest * largest;
    if (big && plane->offset > 0 && (!floor || plane->offset > floor->offset)) floor = *plane;
    std::vector<bool> inlier(remaining.size(), false);
    for (uint32_t i : plane->inliers) inlier[i] = true;
    size_t w = 0;
    for (size_t i = 0; i < remaining.size(); ++i) {
      if (!inlier[i]) remaining[w++] = remaining[i];
    }
    remaining.resize(w);
  }
  if (!floor) {
    return failedPrecondition("floor alignment: no large plane below the camera within " +
                              std::to_string(static_cast<int>(options.max_tilt_deg)) +
                              " deg of the prior up direction");
  }
  return alignToGravity(floor->normal.cast<double>(), floor->offset);
}

Pose alignToGravity(const Eigen::Vector3d& up_C, double height_m) {
  const Eigen::Vector3d z_C = up_C.normalized();
  Eigen::Vector3d x_C = Eigen::Vector3d::UnitZ() - z_C * z_C.z();  // camera forward on the floor
  if (x_C.norm() < 1e-6) x_C = Eigen::Vector3d::UnitX() - z_C * z_C.x();
  x_C.normalize();
  const Eigen::Vector3d y_C = z_C.cross(x_C);
  Eigen::Matrix3d R_C_W;  // columns: the W axes in C
  R_C_W << x_C, y_C, z_C;
  return Pose(Eigen::Matrix3d(R_C_W.transpose()), Eigen::Vector3d(0, 0, height_m));
}

Pose levelFrame(const Eigen::Vector3d& gravity_G) {
  return Pose(Eigen::Quaterniond::FromTwoVectors(-gravity_G, Eigen::Vector3d::UnitZ()),
              Eigen::Vector3d::Zero());
}

StatusOr<Pose> levelFrameOnFloor(std::span<const Eigen::Vector3f> points_C, const Pose& T_G_C,
                                 const Eigen::Vector3d& gravity_G,
                                 const FloorAlignmentOptions& options) {
  const Pose level = levelFrame(gravity_G);
  const Eigen::Vector3d up_C = T_G_C.rotation().inverse() * -gravity_G.normalized();
  ASSIGN_OR_RETURN(const Pose floor, alignToFloor(points_C, up_C, options));
  const double camera_height_m = floor.translation().z();
  const double camera_z = (level * T_G_C).translation().z();
  return Pose(level.rotation(), Eigen::Vector3d(0, 0, camera_height_m - camera_z));
}

std::optional<Pose> levelGroundTruth(const std::optional<Eigen::Vector3d>& gravity_G,
                                     std::span<const Eigen::Vector3f> points_C, const Pose& T_G_C) {
  if (!gravity_G || gravity_G->isApprox(-Eigen::Vector3d::UnitZ())) return std::nullopt;
  auto on_floor = levelFrameOnFloor(points_C, T_G_C, *gravity_G);
  if (on_floor.ok()) return *on_floor;
  log::warn("ground truth levelled by gravity alone: {}", on_floor.status().message());
  return levelFrame(*gravity_G);
}

std::optional<Eigen::Vector3d> upFromAccelerometer(std::span<const sensors::ImuSample> imu,
                                                   const Pose& T_C_I) {
  constexpr double kGravity_m_s2 = 9.81, kMaxDeviation_m_s2 = 0.5;
  if (imu.empty()) return std::nullopt;
  Eigen::Vector3d mean_I = Eigen::Vector3d::Zero();
  for (const auto& sample : imu) mean_I += sample.accel_m_s2;
  mean_I /= static_cast<double>(imu.size());
  if (std::abs(mean_I.norm() - kGravity_m_s2) > kMaxDeviation_m_s2) return std::nullopt;
  return T_C_I.rotation() * mean_I.normalized();
}

}  // namespace flatland::odometry
