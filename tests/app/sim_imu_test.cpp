// The simulated robot's IMU against the body's true motion: standing, it reads gravity and no
// turn; up the flight with a turn, its integrated gyro gives the body's true attitude and its
// specific force (less gravity) the body's true changes of velocity.
#include "app/sim_imu.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "app/sim_body.h"
#include "test_data.h"

namespace flatland::app {
namespace {

constexpr double kFrame_s = 1.0 / 30, kImuRate_hz = 200;

TEST(SimImuTest, StandingItReadsGravityAndNoTurnAtItsRate) {
  const Pose T_W_B(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ())),
                   Eigen::Vector3d(1, 2, 0.3));
  SimImu imu(kImuRate_hz, T_W_B, 0);
  std::vector<sensors::ImuSample> samples;
  for (int k = 1; k <= 30; ++k) {
    const auto more = imu.advance(T_W_B, k * kFrame_s);
    for (const auto& s : more) {
      EXPECT_GT(s.timestamp_s, (k - 1) * kFrame_s);
      EXPECT_LE(s.timestamp_s, k * kFrame_s + 1e-9);
    }
    samples.insert(samples.end(), more.begin(), more.end());
  }
  EXPECT_EQ(samples.size(), 200u) << "one second at 200 Hz";
  for (const auto& s : samples) {
    EXPECT_LT(s.gyro_rad_s.norm(), 1e-9);
    EXPECT_LT((s.accel_m_s2 - Eigen::Vector3d(0, 0, sensors::kStandardGravity_m_s2)).norm(), 1e-9);
  }
}

TEST(SimImuTest, UpTheFlightItsIntegratedReadingsFollowTheBody) {
  const auto world =
      *sensors::SyntheticWorld::load(testing::sourcePath("config/worlds/two_level.yaml"));
  const auto robot = *planning::loadRobotProfile(testing::sourcePath("config/robots/rhex.yaml"));
  SimBody body(world, robot, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3.4, -1, 0)));
  SimCommand up;
  up.stop = false;
  up.gait = planning::Gait::kStairClimb;
  up.carrot_W = {{Eigen::Vector3d(7, -0.6, 1.02), 0}};  // off the fall line: it turns too
  up.speed_limit_m_s = 0.15;
  SimImu imu(kImuRate_hz, body.T_W_B(), 0);
  const Eigen::Vector3d up_W(0, 0, sensors::kStandardGravity_m_s2);
  // Over the climb: the gyro integrated from the start against the true attitude; in each
  // frame, from the frame's true attitude, the specific force less gravity integrated against
  // the true change of velocity.
  Eigen::Quaterniond q_W_B = body.T_W_B().rotation();
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();
  double t_s = 0, max_attitude_error_rad = 0, max_velocity_error_m_s = 0;
  Pose previous = body.T_W_B();
  for (int k = 1; k <= 40 * 30; ++k) {
    body.step(up, kFrame_s);
    const Pose T_W_B = body.T_W_B();
    const double frame_start_s = (k - 1) * kFrame_s;
    Eigen::Vector3d dv_W = Eigen::Vector3d::Zero();
    for (const auto& s : imu.advance(T_W_B, k * kFrame_s)) {
      q_W_B = q_W_B * Eigen::Quaterniond(Eigen::AngleAxisd(
                          s.gyro_rad_s.norm() * (s.timestamp_s - t_s), s.gyro_rad_s.normalized()));
      t_s = s.timestamp_s;
      const Eigen::Vector3d turn = s.gyro_rad_s * (s.timestamp_s - frame_start_s);
      const Eigen::Quaterniond q_then = previous.rotation() * Eigen::Quaterniond(Eigen::AngleAxisd(
                                                                  turn.norm(), turn.normalized()));
      dv_W += (q_then * s.accel_m_s2 - up_W) / kImuRate_hz;
    }
    max_attitude_error_rad =
        std::max(max_attitude_error_rad, q_W_B.angularDistance(T_W_B.rotation()));
    const Eigen::Vector3d true_velocity_W =
        (T_W_B.translation() - previous.translation()) / kFrame_s;
    max_velocity_error_m_s =
        std::max(max_velocity_error_m_s, (dv_W - (true_velocity_W - velocity_W)).norm());
    velocity_W = true_velocity_W;
    previous = T_W_B;
  }
  std::printf("attitude within %.4f rad, change of velocity per frame within %.2g m/s\n",
              max_attitude_error_rad, max_velocity_error_m_s);
  EXPECT_NEAR(body.state().position_W.z(), 1.02, 1e-6) << "the body did not climb";
  EXPECT_LT(max_attitude_error_rad, 0.01);
  EXPECT_LT(max_velocity_error_m_s, 1e-3);
}

}  // namespace
}  // namespace flatland::app
