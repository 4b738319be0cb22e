// Visual odometry on the real recordings in ../shared/data.
#include <gtest/gtest.h>

#include <cstdio>

#include "odometry/trajectory_evaluation.h"
#include "odometry/visual_odometry.h"
#include "sensors/frame_source.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland::odometry {
namespace {

struct Result {
  double ate_m = 0, length_m = 0;
  int failures = 0;
};

// Tracks a dataset from its first true pose; stereo sources get SGBM depth.
Result track(const std::string& uri, double max_dt, const OdometryConfig& vo_config = {}) {
  sensors::SourceConfig config;
  config.uri = uri;
  auto source = sensors::openSource(config, sensors::SyntheticNoiseConfig{});
  EXPECT_TRUE(source.ok()) << source.status();
  const sensors::SourceInfo& info = (*source)->info();
  VisualOdometry vo(vo_config, info.camera);
  const stereo::StereoMatcher matcher{stereo::StereoConfig{}};
  Trajectory estimate, truth;
  Result result;
  sensors::Frame frame;
  while ((*source)->next(frame).value()) {
    if (frame.depth.empty()) {
      auto disparity = matcher.compute(frame.gray, frame.right_gray);
      EXPECT_TRUE(disparity.ok());
      frame.depth = stereo::disparityToDepth(*disparity, info.camera.fx, *info.baseline_m, 0, 40);
    }
    if (estimate.empty()) vo.initialise(*frame.T_W_C_true);
    const VoResult r = vo.track(frame.gray, frame.depth, frame.timestamp_s, frame.imu, info.T_C_I);
    result.failures += r.visual_ok ? 0 : 1;
    estimate.push_back({frame.timestamp_s, r.T_W_C});
    truth.push_back({frame.timestamp_s, *frame.T_W_C_true});
    if (truth.size() > 1) {
      result.length_m +=
          (truth.back().pose.translation() - truth[truth.size() - 2].pose.translation()).norm();
    }
  }
  // ATE compares positions only, so the INS frame's orientation does not matter.
  result.ate_m = computeAte(estimate, truth, max_dt, Alignment::kSe3)->rmse_m;
  std::printf("%s: %zu frames, %.1f m, ATE %.3f m (%.2f %% of the path), %d vision failures\n",
              uri.c_str(), truth.size(), result.length_m, result.ate_m,
              100 * result.ate_m / result.length_m, result.failures);
  return result;
}

// Measured: ATE 0.048 m over the 4.0 m of the 500-frame dev clip (RGB-D, depth and colour not
// exactly registered) with RGBD-ICP, 0.056 m with RANSAC alone, no vision failure; OpenCV's
// RgbdOdometry gets 0.061 m (bench_odometry).
TEST(VisualOdometryRealDataTest, SevenScenesDevRgbdIcpBeatsRansacAlone) {
  FLATLAND_REQUIRE_DATA();
  const std::string uri = "7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev");
  OdometryConfig ransac_only;
  ransac_only.icp_alpha = 1;
  const Result joint = track(uri, 0.001), features = track(uri, 0.001, ransac_only);
  EXPECT_LT(joint.ate_m, 0.055);
  EXPECT_LT(joint.ate_m, 0.95 * features.ate_m);
  EXPECT_LT(features.ate_m, 0.07);
  EXPECT_LE(joint.failures, 5);
}

// Measured: ATE 0.62 m over 64 m of driving (0.97 %) against the GPS/INS positions, stereo
// depth from SGBM.
TEST(VisualOdometryRealDataTest, KarlsruheStereoWithinTwoPercent) {
  FLATLAND_REQUIRE_DATA();
  const Result r = track(
      "kitti:" + flatland::testing::dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev"), 0.001);
  EXPECT_GT(r.length_m, 60);
  EXPECT_LT(r.ate_m, 0.02 * r.length_m);
}

}  // namespace
}  // namespace flatland::odometry
