#include "odometry/visual_odometry.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "odometry/rgbd_icp.h"
#include "odometry/trajectory_evaluation.h"
#include "sensors/synthetic_source.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

struct TrackingRun {
  double ate_m = 0, length_m = 0, max_rotation_error_deg = 0;
  int failures = 0, fill_ins = 0;
};

// Tracks a synthetic world (stereo depth noise) from its first true pose; `blind` frames get
// a black image and no depth, as when the camera fails.
TrackingRun runWorld(const std::string& world, int64_t max_frames, OdometryConfig config = {},
                     const std::vector<int64_t>& blind = {},
                     const sensors::SyntheticNoiseConfig& noise = {}) {
  auto source = sensors::SyntheticSource::open(
      flatland::testing::sourcePath("config/worlds/" + world + ".yaml"), noise, max_frames);
  EXPECT_TRUE(source.ok());
  VisualOdometry vo(config, (*source)->info().camera);
  Trajectory estimate, truth;
  sensors::Frame frame;
  TrackingRun run;
  while ((*source)->next(frame).value()) {
    if (frame.index == 0) vo.initialise(*frame.T_W_C_true);
    if (std::find(blind.begin(), blind.end(), frame.index) != blind.end()) {
      std::fill(frame.gray.data(), frame.gray.data() + frame.gray.size(), 0);
      std::fill(frame.depth.data(), frame.depth.data() + frame.depth.size(),
                std::numeric_limits<float>::quiet_NaN());
    }
    const VoResult r =
        vo.track(frame.gray, frame.depth, frame.timestamp_s, frame.imu, (*source)->info().T_C_I);
    run.failures += r.visual_ok ? 0 : 1;
    run.fill_ins += r.imu_fill_in ? 1 : 0;
    estimate.push_back({frame.timestamp_s, r.T_W_C});
    truth.push_back({frame.timestamp_s, *frame.T_W_C_true});
    run.max_rotation_error_deg = std::max(
        run.max_rotation_error_deg, (frame.T_W_C_true->inverse() * r.T_W_C).angle() * 180 / M_PI);
    if (truth.size() > 1)
      run.length_m +=
          (truth.back().pose.translation() - truth[truth.size() - 2].pose.translation()).norm();
  }
  run.ate_m = computeAte(estimate, truth, 0.001, Alignment::kSe3)->rmse_m;
  std::printf(
      "%s: %zu frames, path %.2f m, ATE %.4f m (%.2f %%), max rotation error %.2f deg, %d "
      "failures, %d IMU fill-ins\n",
      world.c_str(), truth.size(), run.length_m, run.ate_m, 100 * run.ate_m / run.length_m,
      run.max_rotation_error_deg, run.failures, run.fill_ins);
  return run;
}

// Measured: 0.15 % of the 10.5 m path; 2 frames where vision failed and the gyro filled in.
TEST(VisualOdometryTest, TwoLevelWithinOnePercentOfPath) {
  const TrackingRun run = runWorld("two_level", 0);
  EXPECT_LT(run.ate_m, 0.01 * run.length_m);
  EXPECT_LE(run.failures, 5);
}

// Measured: 0.36 deg with the gyro filling in, 1.86 deg with constant velocity.
TEST(VisualOdometryTest, ImuFillInHalvesTheRotationError) {
  std::vector<int64_t> blind;
  for (int64_t k = 60; k < 90; ++k) blind.push_back(k);  // one second without vision, turning
  OdometryConfig with_imu, without_imu;
  without_imu.imu_fill_in = false;
  const TrackingRun a = runWorld("loop", 200, with_imu, blind);
  const TrackingRun b = runWorld("loop", 200, without_imu, blind);
  EXPECT_GE(a.fill_ins, 30);  // the blind frames, and the first one after them (no tracks yet)
  EXPECT_LE(a.fill_ins, 32);
  EXPECT_LE(a.max_rotation_error_deg, 0.5 * b.max_rotation_error_deg);
}

}  // namespace
}  // namespace flatland::odometry

namespace flatland::odometry {
namespace {

// Two noise-free depth images of the ramp ten frames apart: ICP alone, started from the
// identity, recovers their relative pose. (Views of a floor and one wall would not do: ICP
// slides along them, which is why RGBD-ICP keeps the feature term.)
TEST(RgbdIcpTest, RecoversTheMotionBetweenTwoDepthImages) {
  sensors::SyntheticNoiseConfig noise;
  noise.depth_model = "none";
  auto source = sensors::SyntheticSource::open(
      flatland::testing::sourcePath("config/worlds/ramp.yaml"), noise, 11);
  ASSERT_TRUE(source.ok());
  std::vector<sensors::Frame> frames;
  sensors::Frame frame;
  while ((*source)->next(frame).value()) frames.push_back(frame);
  ASSERT_EQ(frames.size(), 11u);
  OdometryConfig config;
  config.icp_alpha = 0;
  config.icp_iterations = 30;
  config.icp_max_correspondence_m = 0.2;  // the frames are 7.5 cm apart
  RgbdIcp icp(config, (*source)->info().camera);
  icp.setSource(frames[0].depth);
  ASSERT_TRUE(icp.hasSource());
  const Pose truth = frames[10].T_W_C_true->inverse() * *frames[0].T_W_C_true;
  ASSERT_GT(truth.translation().norm(), 0.05);  // a real motion to recover
  const IcpResult result = icp.align(frames[10].depth, {}, Pose());
  const Pose error = truth.inverse() * result.T_cur_prev;
  EXPECT_LT(error.translation().norm(), 0.003);
  EXPECT_LT(error.angle() * 180 / M_PI, 0.1);
  EXPECT_GT(result.dense_pairs, 1000);
  EXPECT_LT(result.dense_rms_m, 0.001);
}

// Measured: 0.79 % of the 2.67 m path with ICP alone on Kinect-like depth noise.
TEST(RgbdIcpTest, IcpAloneTracksKinectDepth) {
  sensors::SyntheticNoiseConfig noise;
  noise.depth_model = "kinect";
  OdometryConfig config;
  config.icp_alpha = 0;
  const TrackingRun run = runWorld("two_level", 200, config, {}, noise);
  EXPECT_LT(run.ate_m, 0.015 * run.length_m);
  EXPECT_EQ(run.failures, 0);
}

// Measured: 0.04 % (joint) against 0.05 % (RANSAC only) of the path on noise-free depth.
TEST(RgbdIcpTest, JointOptimisationBeatsFeaturesAloneOnExactDepth) {
  sensors::SyntheticNoiseConfig noise;
  noise.depth_model = "none";
  OdometryConfig joint, ransac_only;
  joint.icp_alpha = 0.5;
  ransac_only.icp_alpha = 1;
  const TrackingRun a = runWorld("two_level", 200, joint, {}, noise);
  const TrackingRun b = runWorld("two_level", 200, ransac_only, {}, noise);
  EXPECT_LT(a.ate_m, 0.9 * b.ate_m);
}

}  // namespace
}  // namespace flatland::odometry

#include "odometry/keyframe_gate.h"

namespace flatland::odometry {
namespace {

Pose translatedBy(double x_m) { return Pose(Eigen::Quaterniond::Identity(), {x_m, 0, 0}); }
Pose turnedBy(double yaw_rad) {
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ())),
              Eigen::Vector3d::Zero());
}

// A keyframe once the camera moved at least 0.1 m or turned at least 0.1 rad.
TEST(KeyframeGateTest, GatesByDistanceOrAngleSinceTheLastKeyframe) {
  KeyframeGate gate(0.1, 0.1);
  EXPECT_TRUE(gate.accept(Pose()));
  EXPECT_FALSE(gate.accept(translatedBy(0.05)));
  EXPECT_FALSE(gate.accept(translatedBy(0.09)));  // measured from the keyframe, not the last frame
  EXPECT_TRUE(gate.accept(translatedBy(0.1)));
  EXPECT_FALSE(gate.accept(translatedBy(0.1) * turnedBy(0.05)));
  EXPECT_TRUE(gate.accept(translatedBy(0.1) * turnedBy(0.15)));
}

TEST(KeyframeGateTest, ZeroThresholdsMakeEveryFrameAKeyframe) {
  KeyframeGate gate(0, 0);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(gate.accept(Pose()));  // even standing still
}

}  // namespace
}  // namespace flatland::odometry
