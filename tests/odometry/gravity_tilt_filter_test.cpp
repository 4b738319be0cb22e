#include "odometry/gravity_tilt_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "sensors/synthetic_world.h"
#include "sensors/trajectory.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

double tiltErrorDeg(const Pose& T_W_C, const Pose& T_W_C_true) {
  const Eigen::Vector3d up_C = T_W_C.rotation().conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true_C = T_W_C_true.rotation().conjugate() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(up_C.dot(up_true_C), -1.0, 1.0)) * 180 / M_PI;
}

// An odometry that drifts in roll at `drift_deg_s` along two_level's path (its walk, turns
// and climb; 30 Hz frames, a 200 Hz IMU with a 0.03 m/s^2 bias and white noise, seeded),
// filtered or not: the largest tilt error over the last two thirds of the path.
double worstTiltDeg(double drift_deg_s, bool filtered) {
  auto world =
      sensors::SyntheticWorld::load(flatland::testing::sourcePath("config/worlds/two_level.yaml"));
  EXPECT_TRUE(world.ok());
  const sensors::Trajectory trajectory(world->spec().trajectory);
  const Pose T_B_C = world->T_B_C(), T_C_I = T_B_C.inverse();  // the IMU at the base
  constexpr double kFrame_s = 1.0 / 30, kSample_s = 1.0 / 200;
  constexpr uint32_t kSeed = 7;
  std::printf("seed %u\n", kSeed);
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> noise(0, 2e-3);
  const Eigen::Vector3d bias = 0.03 * Eigen::Vector3d(1, -1, 1).normalized();
  GravityTiltFilter filter(2.0, 1.0);
  Eigen::Quaterniond correction = Eigen::Quaterniond::Identity();
  double worst = 0;
  int64_t sample = 1;
  for (int64_t k = 0; k * kFrame_s <= trajectory.duration_s(); ++k) {
    const double t = k * kFrame_s;
    std::vector<sensors::ImuSample> imu;
    for (; k > 0 && sample * kSample_s <= t + 1e-12; ++sample) {
      sensors::ImuSample s = trajectory.idealImu(sample * kSample_s, kSample_s);
      for (int a = 0; a < 3; ++a) s.accel_m_s2[a] += bias[a] + noise(rng);
      imu.push_back(s);
    }
    const Pose truth = trajectory.T_W_B(t) * T_B_C;
    const Eigen::Quaterniond drift(
        Eigen::AngleAxisd(drift_deg_s * t * M_PI / 180, Eigen::Vector3d::UnitX()));
    const Pose odometry(correction * drift * truth.rotation(), truth.translation());
    if (filtered) correction = filter.update(t, odometry, imu, T_C_I) * correction;
    const Pose corrected(correction * drift * truth.rotation(), truth.translation());
    if (t > trajectory.duration_s() / 3) worst = std::max(worst, tiltErrorDeg(corrected, truth));
  }
  return worst;
}

TEST(GravityTiltFilterTest, HoldsADriftingOdometrysTiltToGravity) {
  const double drifting = worstTiltDeg(0.1, false), held = worstTiltDeg(0.1, true);
  std::printf("worst tilt error, drift 0.1 deg/s: %.2f deg unfiltered, %.2f deg filtered\n",
              drifting, held);
  EXPECT_GT(drifting, 0.8);
  // The IMU's bias alone tilts its up by 0.17 deg; the filter lags the drift by its time
  // constant (0.1 deg).
  EXPECT_LT(held, 0.4);
}

TEST(GravityTiltFilterTest, LeavesARightTiltRight) {
  const double held = worstTiltDeg(0, true);
  std::printf("worst tilt error without drift, filtered: %.2f deg\n", held);
  EXPECT_LT(held, 0.3);
}

}  // namespace
}  // namespace flatland::odometry
