// An infinite plane n . p + d = 0 with a unit normal n, in whatever frame its points are
// (usually W). Distances are in the units of the points (metres).
#pragma once

#include <Eigen/Core>
#include <span>

#include "core/status.h"

namespace flatland {

class Plane {
 public:
  // `normal` is normalised here; it must be finite and non-zero.
  Plane(const Eigen::Vector3d& normal, double offset);
  static Plane throughPoint(const Eigen::Vector3d& normal, const Eigen::Vector3d& point);

  // Least-squares fit (smallest eigenvector of the weighted covariance). Non-finite points
  // are skipped. Fails with InvalidArgument when fewer than 3 usable points remain or they
  // are (nearly) collinear. `weights` is empty (all 1) or one non-negative weight per point.
  static StatusOr<Plane> fit(std::span<const Eigen::Vector3d> points,
                             std::span<const double> weights = {});

  const Eigen::Vector3d& normal() const { return normal_; }
  double offset() const { return offset_; }

  double signedDistance(const Eigen::Vector3d& point) const { return normal_.dot(point) + offset_; }
  Eigen::Vector3d project(const Eigen::Vector3d& point) const {
    return point - signedDistance(point) * normal_;
  }
  Plane flipped() const { return Plane(-normal_, -offset_); }
  // The same plane with its normal turned to have a non-negative dot product with `towards`.
  Plane orientedTowards(const Eigen::Vector3d& towards) const {
    return normal_.dot(towards) < 0 ? flipped() : *this;
  }

  // Angle between the normals in radians, in [0, pi].
  double angleTo(const Plane& other) const;
  // Angle between the planes ignoring normal orientation, in [0, pi/2].
  double unorientedAngleTo(const Plane& other) const;

 private:
  Eigen::Vector3d normal_;
  double offset_;
};

}  // namespace flatland
