#include "core/pose.h"

#include <gtest/gtest.h>

namespace flatland {
namespace {

Pose samplePose() {
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
              Eigen::Vector3d(0.5, -1.0, 2.0));
}

TEST(PoseTest, ComposeAndInverse) {
  const Pose T_W_C = samplePose();
  EXPECT_TRUE((T_W_C * T_W_C.inverse()).isApprox(Pose::identity(), 1e-12));
  const Eigen::Vector3d p_C(1, 2, 3);
  const Eigen::Vector3d p_W = T_W_C * p_C;
  EXPECT_TRUE((T_W_C.inverse() * p_W).isApprox(p_C, 1e-12));
  const Pose T_C_B(Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX())),
                   Eigen::Vector3d(0, 0.1, 0));
  const Eigen::Vector3d p_B(0.2, 0.3, 0.4);
  EXPECT_TRUE(((T_W_C * T_C_B) * p_B).isApprox(T_W_C * (T_C_B * p_B), 1e-12));
}

TEST(PoseTest, MatrixRoundTrip) {
  const Pose T = samplePose();
  EXPECT_TRUE(Pose::fromMatrix(T.matrix()).isApprox(T, 1e-12));
}

TEST(PoseTest, FromMatrixReorthonormalises) {
  Eigen::Matrix4d M = samplePose().matrix();
  M.topLeftCorner<3, 3>() *= 1.001;  // slightly scaled rotation, as in text pose files
  const Pose T = Pose::fromMatrix(M);
  EXPECT_NEAR(T.rotationMatrix().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(T.isApprox(samplePose(), 1e-6));
}

TEST(PoseTest, ExpLogRoundTrip) {
  Eigen::Matrix<double, 6, 1> twist;
  twist << 0.3, -0.2, 0.5, 0.1, 0.4, -0.6;
  const Pose T = Pose::exp(twist);
  EXPECT_TRUE(T.log().isApprox(twist, 1e-10));
  Eigen::Matrix<double, 6, 1> tiny = twist * 1e-9;
  EXPECT_TRUE(Pose::exp(tiny).log().isApprox(tiny, 1e-15));
  EXPECT_NEAR(T.angle(), twist.tail<3>().norm(), 1e-12);
}

TEST(PoseTest, PureTranslationExp) {
  Eigen::Matrix<double, 6, 1> twist = Eigen::Matrix<double, 6, 1>::Zero();
  twist.head<3>() << 1, 2, 3;
  EXPECT_TRUE(Pose::exp(twist).translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_DOUBLE_EQ(Pose::exp(twist).angle(), 0.0);
}

}  // namespace
}  // namespace flatland
