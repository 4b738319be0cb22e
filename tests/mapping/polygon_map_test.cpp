#include "mapping/polygon_map.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "evaluation/label_evaluation.h"
#include "map_compare.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"
#include "test_data.h"

namespace flatland::mapping {
namespace {
using evaluation::evaluateLabels;
using evaluation::LabelEvaluation;

using flatland::testing::sourcePath;

struct Built {
  std::unique_ptr<sensors::SyntheticSource> source;
  PolygonMap map;
};

// Maps a synthetic world through the renderer (stereo depth noise) with true poses, every
// `stride`-th frame as a keyframe.
std::unique_ptr<Built> buildWorld(const std::string& world, int stride, int64_t max_frames = 0,
                                  MappingConfig config = {}) {
  sensors::SyntheticNoiseConfig noise;
  auto source = sensors::SyntheticSource::open(sourcePath("config/worlds/" + world + ".yaml"),
                                               noise, max_frames);
  EXPECT_TRUE(source.ok()) << source.status();
  auto built = std::make_unique<Built>(Built{std::move(source).value(), PolygonMap(config)});
  sensors::Frame frame;
  for (int64_t k = 0; built->source->next(frame).value(); k += stride) {
    built->source->seek(k + stride);
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, built->source->info().camera, frame.color);
    Keyframe kf{static_cast<uint64_t>(frame.index), *frame.T_W_C_true, cloud.points_C, cloud.colors,
                cloud.width};
    built->map.integrate(kf);
  }
  return built;
}

void print(const char* world, const LabelEvaluation& e, const PolygonMap& map) {
  std::printf(
      "%s: polygons %zu refined %zu ground %.3f level %.3f vertical %.3f stairs-treads %.3f "
      "unmatched %.2f m2 plane rms %.4f m flights %zu\n",
      world, map.polygonCount(), map.refinedPolygons().size(), e.accuracy(Label::kGround),
      e.accuracy(Label::kLevel), e.accuracy(Label::kVertical), e.stairTreadRecall(),
      e.unmatched_area_m2, e.plane_rms_m, map.stairs().size());
  for (int t = 1; t < kLabelCount; ++t) {
    std::printf("  true %-8s:", std::string(labelName(static_cast<Label>(t))).c_str());
    for (int q = 0; q < kLabelCount; ++q) std::printf(" %6.2f", e.confusion_m2[t][q]);
    std::printf("\n");
  }
}

std::vector<MapPolygon> allPolygons(const PolygonMap& map) {
  std::vector<MapPolygon> out;
  for (const auto& [key, cell] : map.cells())
    out.insert(out.end(), cell.polygons.begin(), cell.polygons.end());
  return out;
}

double totalArea(const LabelEvaluation& e) {
  double a = e.unmatched_area_m2;
  for (double v : e.true_area_m2) a += v;
  return a;
}

TEST(PolygonMapTest, TwoLevelLabelsAndStairs) {
  auto built = buildWorld("two_level", 6);
  const LabelEvaluation e = evaluateLabels(allPolygons(built->map), built->source->world(), 0.05);
  print("two_level", e, built->map);
  // Measured (stereo noise, true poses): ground 1.000, level 0.997, vertical 0.954, treads
  // 0.985 (the server's replay of every frame: vertical 0.976). Vertical was 0.865 when
  // sparse cells had every 2nd pixel only and one least-squares pass (0.902 with the passes
  // alone): their few, noisy points tilted walls and risers into ramps. The bound leaves
  // room for the sanitizer builds' compiler, whose rounding moves a few polygons.
  EXPECT_GT(e.accuracy(Label::kGround), 0.95);
  EXPECT_GT(e.accuracy(Label::kLevel), 0.95);
  EXPECT_GT(e.accuracy(Label::kVertical), 0.93);
  EXPECT_GT(e.stairTreadRecall(), 0.9);
  EXPECT_LT(e.unmatched_area_m2, 0.02 * totalArea(e));  // few ghosts
  ASSERT_EQ(built->map.stairs().size(), 1u);
  const StairsFlight& flight = built->map.stairs()[0];
  EXPECT_EQ(flight.steps, 6);  // 5 treads, then the upper floor
  EXPECT_NEAR(flight.rise_m, 0.17, 0.01);
  EXPECT_NEAR(flight.run_m, 0.30, 0.03);
  // Plane error against the stereo noise at the mapped ranges (0.25 px disparity noise):
  // sigma_z = z^2 sigma_d / (f b) is 0.4 cm at 1 m and 3.6 cm at 3 m. Measured 0.4 cm.
  EXPECT_LT(e.plane_rms_m, 0.01);
  // The refined view merges 2x2x2 blocks (the paper reports a factor of 2.5 on average).
  const double reduction =
      static_cast<double>(built->map.polygonCount()) / built->map.refinedPolygons().size();
  std::printf("refinement reduction factor %.2f\n", reduction);
  EXPECT_GT(reduction, 1.8);
}

TEST(PolygonMapTest, StairsWorldFlight) {
  auto built = buildWorld("stairs", 6);
  const LabelEvaluation e = evaluateLabels(allPolygons(built->map), built->source->world(), 0.05);
  print("stairs", e, built->map);
  EXPECT_GT(e.stairTreadRecall(), 0.9);
  EXPECT_GT(e.accuracy(Label::kGround), 0.95);
  EXPECT_GT(e.accuracy(Label::kLevel), 0.95);
  ASSERT_EQ(built->map.stairs().size(), 1u);
  EXPECT_EQ(built->map.stairs()[0].steps, 8);  // 7 treads and the landing
  EXPECT_NEAR(built->map.stairs()[0].rise_m, 0.17, 0.01);
}

TEST(PolygonMapTest, RampIsNeitherLevelNorStairs) {
  auto built = buildWorld("ramp", 6);
  const LabelEvaluation e = evaluateLabels(allPolygons(built->map), built->source->world(), 0.05);
  print("ramp", e, built->map);
  EXPECT_TRUE(built->map.stairs().empty());
  EXPECT_GT(e.accuracy(Label::kUnknown), 0.9);  // the 18 degree slope
  EXPECT_GT(e.accuracy(Label::kGround), 0.95);
}

TEST(PolygonMapTest, StaticSceneConverges) {
  // The same view for 300 frames: merging converges, no ghosts accumulate.
  const auto path = std::filesystem::temp_directory_path() /
                    ("flatland_static_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "name: static\ncamera: {mount_pitch_deg: 30}\n"
                         "trajectory: {waypoints: [[0, 0, 0]], static_frames: 300}\n"
                         "surfaces:\n  - {type: ground, min: [-5, -5], max: [5, 5]}\n"
                         "  - {type: box, min: [1.5, -0.5, 0], max: [2.1, 0.5, 0.5]}\n";
  auto source = sensors::SyntheticSource::open(path.string(), sensors::SyntheticNoiseConfig{}, 0);
  ASSERT_TRUE(source.ok()) << source.status();
  PolygonMap map{MappingConfig{}};
  sensors::Frame frame;
  size_t after_30 = 0;
  while ((*source)->next(frame).value()) {
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    map.integrate(Keyframe{static_cast<uint64_t>(frame.index), *frame.T_W_C_true, cloud.points_C,
                           cloud.colors, cloud.width});
    if (frame.index == 29) after_30 = map.polygonCount();
  }
  std::printf("static: %zu polygons after 30 frames, %zu after 300\n", after_30,
              map.polygonCount());
  EXPECT_NEAR(static_cast<double>(map.polygonCount()), static_cast<double>(after_30),
              0.05 * after_30);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace flatland::mapping

namespace flatland::mapping {
namespace {

// Ids go to polygons that stay new (added, or replacing a weaker one), none to those merged
// away, and a keyframe numbers its new polygons in Z-order of their cells, so that a block's
// get consecutive ids (the lattice polygon code spends a bit or two on such an id).
TEST(PolygonMapTest, IdsAreDenseAndInZOrderOfTheirCells) {
  sensors::SyntheticNoiseConfig noise;
  auto source =
      sensors::SyntheticSource::open(sourcePath("config/worlds/two_level.yaml"), noise, 24);
  ASSERT_TRUE(source.ok()) << source.status();
  PolygonMap map{MappingConfig{}};
  sensors::Frame frame;
  size_t fresh = 0;
  for (int k = 0; (*source)->next(frame).value(); ++k) {
    if (k % 6 != 0) continue;
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    const UpdateStats stats =
        map.integrate(Keyframe{static_cast<uint64_t>(frame.index), *frame.T_W_C_true,
                               cloud.points_C, cloud.colors, cloud.width});
    fresh += stats.added + stats.replaced;
    if (k > 0) continue;
    std::vector<std::pair<uint64_t, uint64_t>> by_cell;  // (Z-order of the cell, id)
    for (const auto& [key, cell] : map.cells())
      for (const auto& p : cell.polygons) by_cell.emplace_back(key.mortonCode(), p.id);
    std::sort(by_cell.begin(), by_cell.end());
    ASSERT_GT(by_cell.size(), 100u);
    for (size_t i = 1; i < by_cell.size(); ++i) EXPECT_LT(by_cell[i - 1].second, by_cell[i].second);
  }
  EXPECT_EQ(map.nextPolygonId(), fresh + 1);
}

// Labels are kept up to date from update to update, relabelling only what an update reached:
// after every keyframe they are those of labelling the whole map afresh, while floors grow,
// treads join flights and labels change.
void expectIncrementalLabelsOfAFreshLabelling(const MappingConfig& config) {
  auto source = sensors::SyntheticSource::open(sourcePath("config/worlds/two_level.yaml"), {}, 0);
  ASSERT_TRUE(source.ok()) << source.status();
  PolygonMap map{config};
  sensors::Frame frame;
  size_t relabelled = 0;
  constexpr int64_t kStride = 12;
  for (int64_t k = 0; (*source)->next(frame).value(); k += kStride) {
    (*source)->seek(k + kStride);
    const sensors::PointCloud cloud =
        stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
    relabelled += map.integrate(Keyframe{static_cast<uint64_t>(frame.index), *frame.T_W_C_true,
                                         cloud.points_C, cloud.colors, cloud.width})
                      .relabelled;
    SCOPED_TRACE("frame " + std::to_string(frame.index));
    flatland::testing::expectLabelsOfAFreshLabelling(map);
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GT(relabelled, 1000u);
  EXPECT_EQ(map.stairs().size(), 1u);
}

TEST(PolygonMapTest, IncrementalLabelsAreThoseOfAFreshLabelling) {
  expectIncrementalLabelsOfAFreshLabelling(MappingConfig{});
}

// With the defaults, the ground wave crosses the links that join level regions. A wave that
// reaches farther changes the ground of regions no polygon of the update is in.
TEST(PolygonMapTest, IncrementalLabelsWhenTheGroundWaveReachesFartherThanRegions) {
  MappingConfig config;
  config.labels.ground_grow_distance_m = 0.04;
  config.labels.ground_grow_angle_deg = 20;
  expectIncrementalLabelsOfAFreshLabelling(config);
}

// The memory figure counts at least every polygon, vertex and surfel, and not wildly more.
TEST(PolygonMapTest, MemoryBytesCoversTheContent) {
  const auto built = buildWorld("flat", 10, 60);
  const PolygonMap& map = built->map;
  size_t content = map.surfelCount() * sizeof(Surfel);
  for (const auto& [key, cell] : map.cells()) {
    for (const auto& p : cell.polygons) {
      content += sizeof(MapPolygon) + p.polygon.vertices2d().size() * sizeof(Eigen::Vector2d) +
                 p.polygon.vertices3d().size() * sizeof(Eigen::Vector3d);
    }
  }
  ASSERT_GT(map.polygonCount(), 100u);
  EXPECT_GE(map.memoryBytes(), content);
  EXPECT_LT(map.memoryBytes(), 4 * content);
}

}  // namespace
}  // namespace flatland::mapping
