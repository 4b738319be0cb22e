#include "core/pose.h"

#include <Eigen/SVD>
#include <cmath>

namespace flatland {
namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Left Jacobian of SO(3) and its inverse; series expansions near zero keep them exact.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / t2 * K +
         (theta - std::sin(theta)) / (t2 * theta) * K * K;
}
Eigen::Matrix3d leftJacobianInverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * K + K * K / 12.0;
  const double t2 = theta * theta;
  const double coefficient = (1.0 / t2) - (1 + std::cos(theta)) / (2 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * K + coefficient * K * K;
}
}  // namespace

Pose Pose::fromMatrix(const Eigen::Matrix4d& T) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.topLeftCorner<3, 3>(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  return Pose(R, T.topRightCorner<3, 1>());
}

Pose Pose::exp(const Eigen::Matrix<double, 6, 1>& twist) {
  const Eigen::Vector3d rho = twist.head<3>();
  const Eigen::Vector3d phi = twist.tail<3>();
  const double theta = phi.norm();
  const Eigen::Quaterniond q = theta < 1e-12
                                   ? Eigen::Quaterniond::Identity()
                                   : Eigen::Quaterniond(Eigen::AngleAxisd(theta, phi / theta));
  return Pose(q, leftJacobian(phi) * rho);
}

Eigen::Matrix4d Pose::matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = rotationMatrix();
  T.topRightCorner<3, 1>() = translation_;
  return T;
}

Pose Pose::inverse() const {
  const Eigen::Quaterniond inv = rotation_.conjugate();
  return Pose(inv, -(inv * translation_));
}

Eigen::Matrix<double, 6, 1> Pose::log() const {
  const Eigen::AngleAxisd aa(rotation_);
  Eigen::Vector3d phi = aa.angle() * aa.axis();
  if (aa.angle() > M_PI) phi = (aa.angle() - 2 * M_PI) * aa.axis();
  Eigen::Matrix<double, 6, 1> twist;
  twist.head<3>() = leftJacobianInverse(phi) * translation_;
  twist.tail<3>() = phi;
  return twist;
}

double Pose::angle() const {
  const double w = std::min(1.0, std::abs(rotation_.w()));
  return 2.0 * std::acos(w);
}

bool Pose::isApprox(const Pose& other, double tolerance) const {
  return (translation_ - other.translation_).norm() <= tolerance &&
         (inverse() * other).angle() <= tolerance;
}

}  // namespace flatland
