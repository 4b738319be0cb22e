// Rigid transforms in 3D (SE3), named by the frames they connect: `T_W_C` maps points in
// the camera frame C into the world frame W, so p_W = T_W_C * p_C and
// T_W_B = T_W_C * T_C_B. Units are metres and radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace flatland {

class Pose {
 public:
  Pose() : rotation_(Eigen::Quaterniond::Identity()), translation_(Eigen::Vector3d::Zero()) {}
  // `rotation` need not be normalised; it is normalised here.
  Pose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation_(rotation.normalized()), translation_(translation) {}
  Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : Pose(Eigen::Quaterniond(rotation), translation) {}

  static Pose identity() { return Pose(); }
  // From a 4x4 homogeneous matrix; the rotation block is re-orthonormalised.
  static Pose fromMatrix(const Eigen::Matrix4d& T);
  // Exponential map of a twist [rho (translation part); phi (axis-angle)].
  static Pose exp(const Eigen::Matrix<double, 6, 1>& twist);

  const Eigen::Quaterniond& rotation() const { return rotation_; }
  Eigen::Matrix3d rotationMatrix() const { return rotation_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return translation_; }
  Eigen::Matrix4d matrix() const;

  Pose inverse() const;
  Pose operator*(const Pose& other) const {
    return Pose(rotation_ * other.rotation_, rotation_ * other.translation_ + translation_);
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation_ * point + translation_;
  }
  // Logarithm: the twist whose exp() is this pose.
  Eigen::Matrix<double, 6, 1> log() const;

  // Rotation angle in radians, in [0, pi].
  double angle() const;
  bool isApprox(const Pose& other, double tolerance = 1e-9) const;

 private:
  Eigen::Quaterniond rotation_;
  Eigen::Vector3d translation_;
};

}  // namespace flatland
