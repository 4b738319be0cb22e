#include "core/plane.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace flatland {

Plane::Plane(const Eigen::Vector3d& normal, double offset) {
  const double norm = normal.norm();
  FLATLAND_CHECK(std::isfinite(norm) && norm > 0, "a plane needs a finite non-zero normal");
  normal_ = normal / norm;
  offset_ = offset / norm;
}

Plane Plane::throughPoint(const Eigen::Vector3d& normal, const Eigen::Vector3d& point) {
  const Eigen::Vector3d n = normal.normalized();
  return Plane(n, -n.dot(point));
}

StatusOr<Plane> Plane::fit(std::span<const Eigen::Vector3d> points,
                           std::span<const double> weights) {
  if (!weights.empty() && weights.size() != points.size()) {
    return invalidArgument("plane fit: " + std::to_string(weights.size()) + " weights for " +
                           std::to_string(points.size()) + " points");
  }
  double total = 0;
  size_t used = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!points[i].allFinite() || !(w > 0) || !std::isfinite(w)) continue;
    mean += w * points[i];
    total += w;
    ++used;
  }
  if (used < 3) {
    return invalidArgument("plane fit needs at least 3 finite points, got " + std::to_string(used));
  }
  mean /= total;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!points[i].allFinite() || !(w > 0) || !std::isfinite(w)) continue;
    const Eigen::Vector3d d = points[i] - mean;
    covariance += w * d * d.transpose();
  }
  covariance /= total;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // ascending
  // Collinear (or coincident) points span at most one direction: no unique plane.
  if (eigenvalues(1) <= 1e-12 * std::max(1.0, eigenvalues(2))) {
    return invalidArgument("plane fit: points are collinear or coincident");
  }
  return throughPoint(solver.eigenvectors().col(0), mean);
}

double Plane::angleTo(const Plane& other) const {
  return std::acos(std::clamp(normal_.dot(other.normal_), -1.0, 1.0));
}

double Plane::unorientedAngleTo(const Plane& other) const {
  return std::acos(std::clamp(std::abs(normal_.dot(other.normal_)), 0.0, 1.0));
}

}  // namespace flatland
