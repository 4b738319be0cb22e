#include <gtest/gtest.h>

#include <cstdio>

#include "evaluation/label_evaluation.h"
#include "map_compare.h"
#include "mapping/polygon_map.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland::mapping {
namespace {
using evaluation::countDuplicateSurfaces;

constexpr int64_t kFrames = 300, kStride = 3, kDriftFrom = 150;

size_t duplicates(const PolygonMap& map) {
  return countDuplicateSurfaces(map, 0.01, 0.05, 15 * M_PI / 180);
}

// two_level mapped through the renderer (stereo noise); keyframes from frame kDriftFrom on are
// posed with `drift` applied in the world, as by odometry that drifted before a loop closure.
PolygonMap buildTwoLevel(const Pose& drift) {
  auto source = sensors::SyntheticSource::open(
      flatland::testing::sourcePath("config/worlds/two_level.yaml"), {}, kFrames);
  EXPECT_TRUE(source.ok());
  PolygonMap map{MappingConfig{}};
  sensors::Frame frame;
  for (int64_t k = 0; (*source)->next(frame).value(); k += kStride) {
    (*source)->seek(k + kStride);
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    const Pose T_W_C = frame.index >= kDriftFrom ? drift * *frame.T_W_C_true : *frame.T_W_C_true;
    map.integrate(Keyframe{static_cast<uint64_t>(frame.index), T_W_C, cloud.points_C, cloud.colors,
                           cloud.width});
  }
  return map;
}

TEST(MapReposeTest, CorrectedKeyframesRemoveTheDuplicateSurfaces) {
  const Pose drift(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(0.02, 0.0, 0.035));
  const PolygonMap truth = buildTwoLevel(Pose());
  PolygonMap map = buildTwoLevel(drift);
  const size_t truth_duplicates = duplicates(truth), drifted_duplicates = duplicates(map);
  const uint64_t version = map.version();
  const size_t drifted_polygons = map.polygonCount();

  std::unordered_map<uint64_t, Pose> corrections;
  for (int64_t i = kDriftFrom; i < kFrames; i += kStride) corrections[i] = drift.inverse();
  const UpdateStats stats = map.repose(corrections);
  const size_t reposed_duplicates = duplicates(map);
  std::printf(
      "duplicate surfaces: %zu with true poses, %zu drifted, %zu after re-posing; polygons %zu "
      "true, %zu drifted, %zu re-posed (%zu merged, %zu cells changed)\n",
      truth_duplicates, drifted_duplicates, reposed_duplicates, truth.polygonCount(),
      drifted_polygons, map.polygonCount(), stats.merged, stats.cells_changed);
  ASSERT_GE(drifted_duplicates, 20u);  // the drift does double surfaces
  EXPECT_LE(reposed_duplicates, 0.2 * drifted_duplicates);
  EXPECT_EQ(map.version(), version + 1);
  EXPECT_GT(stats.cells_changed, 0u);
  EXPECT_FALSE(map.changedSince(version).empty());
  EXPECT_NEAR(static_cast<double>(map.polygonCount()), static_cast<double>(truth.polygonCount()),
              0.1 * truth.polygonCount());
  flatland::testing::expectLabelsOfAFreshLabelling(map);
  // Re-posing nothing changes nothing.
  EXPECT_EQ(map.repose({}).cells_changed, 0u);
  EXPECT_EQ(map.version(), version + 1);
}

}  // namespace
}  // namespace flatland::mapping
