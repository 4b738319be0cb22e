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

// Tracks frames [first_frame, first_frame + max_frames) of a dataset (0: to its end) from the
// first one's true pose; stereo sources get SGBM depth.
Result track(const std::string& uri, double max_dt, const OdometryConfig& vo_config = {},
             int64_t first_frame = 0, int64_t max_frames = 0) {
  sensors::SourceConfig config;
  config.uri = uri;
  config.first_frame = first_frame;
  config.max_frames = max_frames;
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

// Henry et al. 2010's claim, on each half of the 500-frame dev clip (RGB-D, depth and colour
// not exactly registered), each tracked from its own first frame. Measured, frame to frame:
// ATE 0.024 m with RGBD-ICP, 0.025 m with RANSAC alone on the first half; 0.044 and 0.046 m on
// the second (over the whole clip RANSAC alone is the better, 0.044 against 0.048 m); OpenCV's
// RgbdICPOdometry gets 0.025 and 0.046 m (bench_odometry). No vision failure.
TEST(VisualOdometryRealDataTest, SevenScenesDevRgbdIcpBeatsRansacAloneOnEachHalf) {
  FLATLAND_REQUIRE_DATA();
  const std::string uri = "7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev");
  OdometryConfig ransac_only;
  ransac_only.icp_alpha = 1;
  const Result joint_first = track(uri, 0.001, {}, 0, 250),
               features_first = track(uri, 0.001, ransac_only, 0, 250);
  const Result joint_second = track(uri, 0.001, {}, 250),
               features_second = track(uri, 0.001, ransac_only, 250);
  EXPECT_LT(joint_first.ate_m, 0.03);
  EXPECT_LT(joint_first.ate_m, features_first.ate_m);
  EXPECT_LT(joint_second.ate_m, 0.05);
  EXPECT_LT(joint_second.ate_m, features_second.ate_m);
  EXPECT_EQ(joint_first.failures + joint_second.failures, 0);
}

// Against keyframes (keyframe_min_inlier_fraction 0.85, chosen on the first half), on the
// second half, which it was not chosen on. Measured: ATE 0.036 m, against 0.044 m frame to frame.
TEST(VisualOdometryRealDataTest, SevenScenesDevKeyframeTrackingBeatsFrameToFrameOnTheUnseenHalf) {
  FLATLAND_REQUIRE_DATA();
  const std::string uri = "7scenes:" + flatland::testing::dataPath("rgbd/7scenes-redkitchen-dev");
  OdometryConfig keyframes;
  keyframes.keyframe_min_inlier_fraction = 0.85;
  const Result tracked = track(uri, 0.001, keyframes, 250),
               frame_to_frame = track(uri, 0.001, {}, 250);
  EXPECT_LT(tracked.ate_m, 0.9 * frame_to_frame.ate_m);
  EXPECT_EQ(tracked.failures, 0);
}

// Measured: ATE 0.82 m over 64 m of driving (1.28 %) against the GPS/INS positions, stereo
// depth from SGBM over the coarse match's ranges (0.70 m over the whole range).
TEST(VisualOdometryRealDataTest, KarlsruheStereoWithinTwoPercent) {
  FLATLAND_REQUIRE_DATA();
  const Result r = track(
      "kitti:" + flatland::testing::dataPath("stereo/karlsruhe-2010-03-09-drive-0023-dev"), 0.001);
  EXPECT_GT(r.length_m, 60);
  EXPECT_LT(r.ate_m, 0.02 * r.length_m);
}

}  // namespace
}  // namespace flatland::odometry
