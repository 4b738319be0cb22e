#include "odometry/floor_alignment.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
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
  // The other two points of a hypothesis near the first in the cloud's order (nearby pixels
  // of an organized cloud): mostly on its surface, so that a floor filling a tenth of the view
  // is drawn in a twentieth of the hypotheses rather than a thousandth.
  const size_t window = std::max<size_t>(16, points.size() / 64);
  std::uniform_int_distribution<size_t> near(0, 2 * window);
  const auto around = [&](size_t i) {  // within `window` of i, clamped to the cloud
    const size_t j = i + near(rng);
    return j < window ? size_t{0} : std::min(j - window, points.size() - 1);
  };
  std::optional<LevelPlane> best;
  size_t best_count = 0;
  for (int it = 0; it < iterations; ++it) {
    const size_t first = pick(rng);
    const Eigen::Vector3f& a = points[first];
    Eigen::Vector3f n = (points[around(first)] - a).cross(points[around(first)] - a);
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
  const auto collect_inliers = [&] {
    best->inliers.clear();
    for (uint32_t i = 0; i < points.size(); ++i) {
      if (std::abs(best->normal.dot(points[i]) + best->offset) < inlier_m)
        best->inliers.push_back(i);
    }
  };
  collect_inliers();
  // The hypothesis' nearby points fix its normal only roughly: the least-squares plane of its
  // inliers.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (uint32_t i : best->inliers) centroid += points[i].cast<double>();
  centroid /= static_cast<double>(best->inliers.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (uint32_t i : best->inliers) {
    const Eigen::Vector3d d = points[i].cast<double>() - centroid;
    scatter += d * d.transpose();
  }
  Eigen::Vector3f n =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0).cast<float>();
  if (n.dot(up) < 0) n = -n;
  if (n.dot(up) >= cos_tilt) {
    best->normal = n;
    best->offset = -n.dot(centroid.cast<float>());
    collect_inliers();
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
  std::vector<LevelPlane> candidates;  // level planes, largest first
  for (int k = 0; k < options.candidate_planes && remaining.size() > 100; ++k) {
    auto plane = bestLevelPlane(remaining, up, cos_tilt, static_cast<float>(options.inlier_m),
                                options.iterations, rng);
    if (!plane || plane->inliers.size() < 50) break;
    std::vector<bool> inlier(remaining.size(), false);
    for (uint32_t i : plane->inliers) inlier[i] = true;
    size_t w = 0;
    for (size_t i = 0; i < remaining.size(); ++i) {
      if (!inlier[i]) remaining[w++] = remaining[i];
    }
    remaining.resize(w);
    candidates.push_back(std::move(*plane));
  }
  // Up is the normal the most points share: level surfaces (floor, treads, table tops) are
  // parallel, and a slope through several of them (a staircase's pitch) is not. The floor is
  // the lowest large plane of that normal (the camera is highest above it).
  const float cos_parallel = static_cast<float>(std::cos(options.parallel_deg * M_PI / 180));
  const auto parallel = [&](const LevelPlane& a, const LevelPlane& b) {
    return a.normal.dot(b.normal) >= cos_parallel;
  };
  const LevelPlane* up_plane = nullptr;
  size_t up_support = 0;
  for (const LevelPlane& c : candidates) {
    size_t support = 0;
    for (const LevelPlane& d : candidates) support += parallel(c, d) ? d.inliers.size() : 0;
    if (support > up_support) {
      up_support = support;
      up_plane = &c;
    }
  }
  std::optional<LevelPlane> floor;
  if (up_plane != nullptr) {
    size_t largest = 0;
    for (const LevelPlane& c : candidates)
      if (parallel(c, *up_plane)) largest = std::max(largest, c.inliers.size());
    for (const LevelPlane& c : candidates) {
      const bool big = c.inliers.size() >= options.min_share_of_largest * largest;
      if (parallel(c, *up_plane) && big && c.offset > 0 && (!floor || c.offset > floor->offset))
        floor = c;
    }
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
  // The floor's height along gravity (which the recording knows better than one view's plane
  // fit): the median of its points' heights in the level frame.
  const Pose T_L_C = level * T_G_C;
  std::vector<double> heights;
  for (const Eigen::Vector3f& p_C : points_C) {
    if (!p_C.allFinite()) continue;
    const Eigen::Vector3d p = p_C.cast<double>();
    if (std::abs((floor * p).z()) < options.inlier_m) heights.push_back((T_L_C * p).z());
  }
  if (heights.empty()) return failedPrecondition("floor alignment: no floor points");
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  return Pose(level.rotation(), Eigen::Vector3d(0, 0, -heights[heights.size() / 2]));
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
