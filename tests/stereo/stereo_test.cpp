#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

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

struct DepthAccuracy {
  double valid_fraction;       // of the pixels with a true depth under 6 m
  double median_disparity_px;  // median |d - d_true| in full-resolution pixels
};

// synthetic:flat's first pair without noise, matched with `stereo`, against the true depth.
DepthAccuracy syntheticPairAccuracy(StereoConfig stereo) {
  sensors::SourceConfig config;
  config.uri = "synthetic:flat";
  config.worlds_dir = sourcePath("config/worlds");
  config.max_frames = 1;
  sensors::SyntheticNoiseConfig noise;
  noise.depth_model = "none";
  noise.hole_fraction = 0;
  noise.render_right_image = true;
  auto source = sensors::openSource(config, noise);
  EXPECT_TRUE(source.ok());
  sensors::Frame frame;
  EXPECT_TRUE((*source)->next(frame).value());
  stereo.fill_holes = false;
  const auto disparity = StereoMatcher(stereo).compute(frame.gray, frame.right_gray);
  EXPECT_TRUE(disparity.ok());
  const auto& info = (*source)->info();
  const double fb = info.camera.fx * *info.baseline_m;
  const DepthImage depth = disparityToDepth(*disparity, info.camera.fx, *info.baseline_m, 0, 10);
  std::vector<double> errors;
  int valid = 0, truth = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    const float z_true = frame.depth.data()[i];
    if (!std::isfinite(z_true) || z_true > 6) continue;
    ++truth;
    if (!std::isfinite(depth.data()[i])) continue;
    ++valid;
    // |dz| / z^2 = |dd| / (f b)
    errors.push_back(fb * std::abs(depth.data()[i] - z_true) / (z_true * z_true));
  }
  EXPECT_GT(truth, 100000);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return {static_cast<double>(valid) / truth, errors[errors.size() / 2]};
}

TEST(StereoMatcherTest, SyntheticPairGivesAccurateDepth) {
  const DepthAccuracy full = syntheticPairAccuracy(StereoConfig{});
  std::printf("full resolution: %.1f %% valid, median disparity error %.2f px\n",
              100 * full.valid_fraction, full.median_disparity_px);
  EXPECT_GT(full.valid_fraction, 0.75);  // measured 0.79 (left band, far rows)
  // Measured 0.15 px on the steeply slanted floor, where SGBM's fronto-parallel windows are at
  // their worst.
  EXPECT_LT(full.median_disparity_px, 0.5);
}

// Matching at half resolution (stereo.downsample 2, the street setting) coarsens the disparity
// by about its factor, and no more.
TEST(StereoMatcherTest, HalfResolutionMatchingStaysWithinItsFactor) {
  StereoConfig half;
  half.downsample = 2;
  const DepthAccuracy accuracy = syntheticPairAccuracy(half);
  std::printf("half resolution: %.1f %% valid, median disparity error %.2f px\n",
              100 * accuracy.valid_fraction, accuracy.median_disparity_px);
  EXPECT_GT(accuracy.valid_fraction, 0.75);      // measured 0.80
  EXPECT_LT(accuracy.median_disparity_px, 0.5);  // measured 0.24 px (0.15 at full size)
  StereoConfig uneven;
  uneven.downsample = 2;
  uneven.num_disparities = 48;  // 24 at half resolution: not a multiple of 16
  EXPECT_NE(uneven.validate().message().find("num_disparities"), std::string::npos);
  uneven.downsample = 3;
  EXPECT_NE(uneven.validate().message().find("downsample"), std::string::npos);
}

// Searching only the ranges a quarter-resolution match finds loses no more than the isolated
// clusters it leaves out: over frames of two_level (the flight's treads up close) and stairs,
// bad-2.0 against the rendered truth is no worse than with the whole range by more than the
// outlier fraction, and better over all of them.
TEST(StereoMatcherTest, TheCoarseRangeLosesAtMostItsOutliersOfTheSyntheticWorlds) {
  StereoConfig whole;
  whole.coarse_range = false;
  const StereoMatcher coarse{StereoConfig{}}, full{whole};
  sensors::SyntheticNoiseConfig noise;
  noise.render_right_image = true;
  const std::vector<std::pair<const char*, int64_t>> worlds = {{"two_level", 700}, {"stairs", 500}};
  double coarse_bad = 0, whole_bad = 0;  // sums over the frames
  for (const auto& [world, frames] : worlds) {
    for (int64_t first = 0; first <= frames; first += 100) {
      sensors::SourceConfig config;
      config.uri = std::string("synthetic:") + world;
      config.worlds_dir = sourcePath("config/worlds");
      config.first_frame = first;
      config.max_frames = 1;
      auto evaluate = [&](const StereoMatcher& m) {
        auto source = sensors::openSource(config, noise);
        EXPECT_TRUE(source.ok()) << source.status();
        auto result = evaluateStereo(
            **source, [&](const GrayImage& l, const GrayImage& r) { return m.compute(l, r); });
        EXPECT_TRUE(result.ok()) << result.status();
        return result.ok() ? *result : StereoEvaluation{};
      };
      const StereoEvaluation a = evaluate(coarse), b = evaluate(full);
      ASSERT_EQ(a.pairs_with_truth, 1);
      std::printf("%s frame %ld: bad-2.0 %.2f %% (coarse range), %.2f %% (whole range)\n", world,
                  static_cast<long>(first), 100 * a.bad_fraction, 100 * b.bad_fraction);
      EXPECT_LE(a.bad_fraction, b.bad_fraction + StereoConfig{}.coarse_range_outlier_fraction)
          << world << " frame " << first;
      coarse_bad += a.bad_fraction, whole_bad += b.bad_fraction;
    }
  }
  EXPECT_LT(coarse_bad, whole_bad);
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
    // Measured: 9.7 % (Motorcycle) and 14.5 % (Aloe) with the defaults; 15.8 and 14.5 %
    // searching the whole range.
    EXPECT_LT(a.bad_fraction, 0.16) << dir;
    EXPECT_LT(a.bad_fraction, b.bad_fraction) << dir;
  }
}

}  // namespace
}  // namespace flatland::stereo
