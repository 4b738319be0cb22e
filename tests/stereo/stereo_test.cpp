#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sensors/frame_source.h"
#include "stereo/stereo_evaluation.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland::stereo {
namespace {

using flatland::testing::dataPath;
using flatland::testing::sourcePath;

TEST(StereoConversionTest, DisparityToDepthAndCloud) {
  DisparityImage d(4, 2, 10.0f);
  d.at(1, 0) = std::nanf("");
  d.at(2, 0) = 0.5f;   // 1000 * 0.1 / 0.5 = 200 m: beyond max depth
  d.at(3, 1) = -3.0f;  // non-positive after the offset
  const DepthImage z = disparityToDepth(d, 1000, 0.1, 0, 50);
  EXPECT_FLOAT_EQ(z.at(0, 0), 10.0f);
  EXPECT_TRUE(std::isnan(z.at(1, 0)));
  EXPECT_TRUE(std::isnan(z.at(2, 0)));
  EXPECT_TRUE(std::isnan(z.at(3, 1)));
  EXPECT_FLOAT_EQ(disparityToDepth(d, 1000, 0.1, 10, 50).at(0, 0), 5.0f);  // Middlebury doffs

  const sensors::PinholeCamera camera{4, 2, 100, 100, 2, 1, {}};
  const sensors::PointCloud cloud = depthToCloud(z, camera);
  ASSERT_TRUE(cloud.organized());
  EXPECT_TRUE(cloud.points_C[0].isApprox(Eigen::Vector3f(-0.2f, -0.1f, 10.0f)));
  EXPECT_TRUE(std::isnan(cloud.points_C[1].z()));
}

TEST(StereoConversionTest, FillHolesTakesTheBackground) {
  DisparityImage d(6, 1, std::nanf(""));
  d.at(0, 0) = 20;
  d.at(3, 0) = 5;
  fillHoles(d);
  EXPECT_FLOAT_EQ(d.at(1, 0), 5);  // between 20 and 5: the farther one
  EXPECT_FLOAT_EQ(d.at(4, 0), 5);  // only a left neighbour
  EXPECT_FLOAT_EQ(d.at(5, 0), 5);
}

TEST(StereoMatcherTest, BadInputs) {
  const StereoMatcher matcher{StereoConfig{}};
  EXPECT_FALSE(matcher.compute(GrayImage(), GrayImage()).ok());
  EXPECT_FALSE(matcher.compute(GrayImage(640, 480), GrayImage(320, 240)).ok());
  EXPECT_FALSE(
      matcher.compute(GrayImage(100, 50), GrayImage(100, 50)).ok());  // narrower than range
}

TEST(StereoMatcherTest, SyntheticPairGivesAccurateDepth) {
  sensors::SourceConfig config;
  config.uri = "synthetic:flat";
  config.worlds_dir = sourcePath("config/worlds");
  config.max_frames = 1;
  sensors::SyntheticNoiseConfig noise;
  noise.depth_model = "none";
  noise.hole_fraction = 0;
  auto source = sensors::openSource(config, noise);
  ASSERT_TRUE(source.ok());
  sensors::Frame frame;
  ASSERT_TRUE((*source)->next(frame).value());
  StereoConfig stereo;
  stereo.fill_holes = false;
  const auto disparity = StereoMatcher(stereo).compute(frame.gray, frame.right_gray);
  ASSERT_TRUE(disparity.ok());
  const auto& info = (*source)->info();
  const DepthImage depth = disparityToDepth(*disparity, info.camera.fx, *info.baseline_m, 0, 10);
  std::vector<double> errors;
  int valid = 0, truth = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    const float z_true = frame.depth.data()[i];
    if (!std::isfinite(z_true) || z_true > 6) continue;
    ++truth;
    if (!std::isfinite(depth.data()[i])) continue;
    ++valid;
    errors.push_back(std::abs(depth.data()[i] - z_true) / (z_true * z_true));
  }
  ASSERT_GT(truth, 100000);
  EXPECT_GT(static_cast<double>(valid) / truth, 0.75);  // measured 0.79 (left band, far rows)
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  // |dz| / z^2 = |dd| / (f b): a median disparity error under 0.5 px (measured 0.35 px on the
  // steeply slanted floor, where SGBM's fronto-parallel windows are at their worst).
  EXPECT_LT(errors[errors.size() / 2], 0.5 / (info.camera.fx * *info.baseline_m));
}

StereoEvaluation evaluate(const std::string& uri, const DisparityFunction& f) {
  sensors::SourceConfig config;
  config.uri = uri;
  auto source = sensors::openSource(config, sensors::SyntheticNoiseConfig{});
  EXPECT_TRUE(source.ok());
  auto result = evaluateStereo(**source, f);
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? *result : StereoEvaluation{};
}

TEST(StereoRealDataTest, MiddleburyBad2BeatsOpenCvDefaults) {
  FLATLAND_REQUIRE_DATA();
  const StereoMatcher ours{StereoConfig{}};
  StereoConfig plain;  // OpenCV's own defaults apart from the disparity range
  plain.algorithm = "sgbm";
  plain.block_size = 3;
  plain.p1 = 1;  // the closest our config gets to P1 = P2 = 0: near-zero smoothness
  plain.p2 = 2;
  plain.uniqueness_ratio = 10;
  plain.speckle_window_size = 0;
  plain.fill_holes = false;
  const StereoMatcher peer{plain};
  for (const char* dir : {"stereo/middlebury-motorcycle", "stereo/opencv-samples"}) {
    const std::string uri = std::string("middlebury:") + dataPath(dir);
    const auto a =
        evaluate(uri, [&](const GrayImage& l, const GrayImage& r) { return ours.compute(l, r); });
    const auto b =
        evaluate(uri, [&](const GrayImage& l, const GrayImage& r) { return peer.compute(l, r); });
    EXPECT_EQ(a.pairs_with_truth, 1);
    // Measured: 15.8 % (Motorcycle) and 14.5 % (Aloe) with the defaults.
    EXPECT_LT(a.bad_fraction, 0.18) << dir;
    EXPECT_LT(a.bad_fraction, b.bad_fraction) << dir;
  }
}

}  // namespace
}  // namespace flatland::stereo
