#include "mapping/local_model.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "mapping/polygon_map.h"

namespace flatland::mapping {
namespace {

std::vector<Eigen::Vector3f> noisyPlane(const Eigen::Vector3d& n, double d, int count, double noise,
                                        double outliers, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.01, 0.09);
  std::normal_distribution<double> g(0, noise);
  const Plane plane(n, d);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (i < outliers * count) {
      out.push_back(p.cast<float>());  // uniform in the cell
      continue;
    }
    out.push_back((plane.project(p) + g(rng) * plane.normal()).cast<float>());
  }
  return out;
}

TEST(RmsacTest, FindsThePlaneDespiteOutliers) {
  std::mt19937 rng(3);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, 0.1, 1).normalized();
  for (bool pretest : {true, false}) {
    const auto points = noisyPlane(n, -0.05, 300, 0.003, 0.3, rng);
    const RmsacResult fit = fitPlaneRmsac(points, 0.01, 200, pretest, rng);
    ASSERT_TRUE(fit.found);
    EXPECT_GT(std::abs(fit.normal.dot(n)), std::cos(2 * M_PI / 180));
    EXPECT_GE(fit.inliers.size(), 200u);  // 210 true inliers
    EXPECT_LE(fit.inliers.size(), 240u);
  }
}

TEST(RmsacTest, SliversHaveNoSpread) {
  std::mt19937 rng(4);
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 50; ++i) line.emplace_back(0.002f * i, 0.0001f * (i % 3), 0.05f);
  const RmsacResult fit = fitPlaneRmsac(line, 0.01, 100, true, rng);
  EXPECT_LT(fit.minor_spread_m, 0.001);
}

// A cell holding a floor and a wall: n_poly 2 finds both (the second plane in the points the
// first left), each with the support of its own points; n_poly 1 only the larger.
TEST(LocalModelTest, SecondPlaneOfACellIsFoundInThePointsTheFirstLeft) {
  std::mt19937 rng(5);
  auto floor = noisyPlane(Eigen::Vector3d::UnitZ(), -0.02, 300, 0.002, 0, rng);
  auto wall = noisyPlane(Eigen::Vector3d::UnitX(), -0.07, 240, 0.002, 0, rng);
  std::erase_if(wall, [](const Eigen::Vector3f& p) { return p.z() < 0.05f; });  // off the floor
  const size_t wall_points = wall.size();
  floor.insert(floor.end(), wall.begin(), wall.end());
  const CellDecomposition cells = decompose(floor, {}, 0.1);
  ASSERT_EQ(cells.cells.size(), 1u);
  MappingConfig config;
  for (int n_poly : {1, 2}) {
    config.n_poly = n_poly;
    const std::vector<LocalPolygon> polygons = LocalModelBuilder(config).build(cells, 1);
    ASSERT_EQ(polygons.size(), static_cast<size_t>(n_poly));
    EXPECT_GT(std::abs(polygons[0].polygon.plane().normal().z()), std::cos(2 * M_PI / 180));
    EXPECT_EQ(polygons[0].support, 300);
    if (n_poly == 1) continue;
    EXPECT_GT(std::abs(polygons[1].polygon.plane().normal().x()), std::cos(2 * M_PI / 180));
    EXPECT_EQ(polygons[1].support, static_cast<int64_t>(wall_points));
  }
}

TEST(DecomposeTest, GroupsPointsByGlobalCell) {
  const std::vector<Eigen::Vector3f> points = {{0.05f, 0.05f, 0.05f},
                                               {0.15f, 0.05f, 0.05f},
                                               {0.06f, 0.01f, 0.09f},
                                               {NAN, 0, 0},
                                               {-0.05f, 0, 0}};
  const CellDecomposition d = decompose(points, {}, 0.1);
  ASSERT_EQ(d.cells.size(), 3u);
  EXPECT_EQ(d.points_W.size(), 4u);  // NaN dropped
  for (size_t c = 0; c < d.cells.size(); ++c) {
    for (uint32_t i = d.offsets[c]; i < d.offsets[c + 1]; ++i) {
      EXPECT_EQ(CellKey::fromPoint(d.points_W[i].cast<double>(), 0.1), d.cells[c]);
    }
  }
}

// An organized side x side cloud: the left half 1 m away in one cell (columns 1 cm apart, the
// rows spanning 8 cm), the right half 2.5 m away, each column 10 cm apart (its own cell).
std::vector<Eigen::Vector3f> nearAndFarHalves(int side) {
  const float row_pitch_m = 0.08f / static_cast<float>(side);
  std::vector<Eigen::Vector3f> points_C;
  for (int row = 0; row < side; ++row) {
    for (int col = 0; col < side; ++col) {
      const bool near = col < side / 2;
      points_C.emplace_back(near ? 0.01f * col + 0.005f : 0.1f * col + 0.05f,
                            row_pitch_m * (row + 0.5f), near ? 1.05f : 2.55f);
    }
  }
  return points_C;
}

TEST(DecomposeTest, SparseCellsGetEveryPixelCountingOnlyTheGrids) {
  std::vector<Eigen::Vector3f> points_C = nearAndFarHalves(8);  // one pixel missing
  points_C[8 * 1 + 5] = Eigen::Vector3f::Constant(NAN);
  MappingConfig config;
  config.point_stride = 2;
  config.densify_below_points = 5;  // the near cell has 8 grid points, each far one 4 or 0
  const Keyframe keyframe{1, Pose(), points_C, {}, 8};
  const CellDecomposition d = decomposeKeyframe(keyframe, config);
  // Near: the grid's 8 of 32; far: the 4 columns with grid points (4, 6) take their
  // neighbours (5, 7) too: every finite pixel, 31, of which 8 on the grid.
  ASSERT_EQ(d.points_W.size(), 8u + 31u);
  ASSERT_EQ(d.support_weight.size(), d.points_W.size());
  size_t near = 0, support = 0;
  for (size_t i = 0; i < d.points_W.size(); ++i) {
    near += d.points_W[i].z() < 2;
    support += d.support_weight[i];
    if (d.points_W[i].z() < 2) {
      EXPECT_EQ(d.support_weight[i], 1);
    }
  }
  EXPECT_EQ(near, 8u);
  EXPECT_EQ(support, 16u);

  config.densify_below_points = 0;  // never: the grid alone
  EXPECT_EQ(decomposeKeyframe(keyframe, config).points_W.size(), 16u);
  config.densify_below_points = 5;
  config.max_range_m = 2.0;  // the far half is out of range
  EXPECT_EQ(decomposeKeyframe(keyframe, config).points_W.size(), 8u);
}

// A camera near the edge of the packable range: the points beyond it are dropped, the others
// keyed as CellKey::fromPoint keys them (the keying skips the range test only when the
// camera's whole reach is inside).
TEST(DecomposeTest, PointsBeyondThePackableRangeAreDropped) {
  MappingConfig config;
  config.point_stride = 1;
  const double edge_m = (CellKey::kMaxAbsCoordinate + 1) * config.cell_size_m;
  std::vector<Eigen::Vector3f> points_C;
  for (int i = 0; i < 8; ++i) points_C.emplace_back(0.25f * static_cast<float>(i) - 1, 0, 0);
  const Pose T_W_C(Eigen::Quaterniond::Identity(), Eigen::Vector3d(edge_m - 0.5, 0, 0));
  const CellDecomposition d = decomposeKeyframe(Keyframe{1, T_W_C, points_C, {}, 8}, config);
  EXPECT_EQ(d.points_W.size(), 6u);  // x_C 0.5 and 0.75 land beyond the edge
  for (size_t c = 0; c < d.cells.size(); ++c) {
    EXPECT_TRUE(d.cells[c].inPackableRange());
    for (uint32_t i = d.offsets[c]; i < d.offsets[c + 1]; ++i)
      EXPECT_EQ(CellKey::fromPoint(d.points_W[i].cast<double>(), config.cell_size_m), d.cells[c]);
  }
}

TEST(DecomposeTest, DenseCellsKeepEveryOtherGridRowAndColumnEachStandingForFour) {
  const std::vector<Eigen::Vector3f> points_C = nearAndFarHalves(16);
  MappingConfig config;
  config.point_stride = 2;
  config.densify_below_points = 0;
  config.thin_above_points = 20;  // the near cell has 32 grid points, each far one 8 or 0
  ASSERT_TRUE(config.validate().ok());
  const Keyframe keyframe{1, Pose(), points_C, {}, 16};
  const CellDecomposition d = decomposeKeyframe(keyframe, config);
  ASSERT_EQ(d.support_weight.size(), d.points_W.size());
  size_t near = 0, near_support = 0, far = 0, far_support = 0;
  for (size_t i = 0; i < d.points_W.size(); ++i) {
    const bool is_near = d.points_W[i].z() < 2;
    (is_near ? near : far) += 1;
    (is_near ? near_support : far_support) += d.support_weight[i];
  }
  // Near: grid rows 0, 4, 8, 12 and columns 0, 4 of the grid's 8 x 4; its support stays 32.
  EXPECT_EQ(near, 8u);
  EXPECT_EQ(near_support, 32u);
  EXPECT_EQ(far, 32u);  // 4 columns of 8 grid points, untouched
  EXPECT_EQ(far_support, 32u);

  config.thin_above_points = 0;  // never
  EXPECT_EQ(decomposeKeyframe(keyframe, config).points_W.size(), 64u);
  // A cell cannot be both sparse and dense.
  config.densify_below_points = 64;
  config.thin_above_points = 64;
  const Status invalid = config.validate();
  EXPECT_NE(invalid.message().find("thin_above_points (64) must be 0 or above "
                                   "densify_below_points (64)"),
            std::string::npos)
      << invalid;
}

// A flat 1 m x 1 m floor patch at height z seen from above, as a keyframe cloud.
std::vector<Eigen::Vector3f> floorPatch(double z, double x0, std::mt19937& rng,
                                        double noise = 0.002) {
  std::normal_distribution<double> g(0, noise);
  std::vector<Eigen::Vector3f> points;
  for (double x = x0 + 0.005; x < x0 + 1; x += 0.01) {
    for (double y = 0.005; y < 1; y += 0.01) points.emplace_back(x, y, z + g(rng));
  }
  return points;
}

// The steps' times are each measured once: together they fit in the update's own time.
TEST(PolygonMapUnitTest, StepTimesAddUpWithinTheUpdate) {
  MappingConfig config;
  config.max_range_m = 100;
  PolygonMap map(config);
  std::mt19937 rng(6);
  const auto floor = floorPatch(0.0, 0, rng);
  const auto start = std::chrono::steady_clock::now();
  const UpdateTimes t = map.integrate(Keyframe{1, Pose(), floor, {}, 0}).times;
  const double update_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  double sum_ms = 0;
  for (const auto& [name, ms] : t.steps()) {
    EXPECT_GE(ms, 0) << name;
    sum_ms += ms;
  }
  EXPECT_GT(t.decompose_ms, 0);    // 10,000 points
  EXPECT_GT(t.local_model_ms, 0);  // 100 planes
  EXPECT_LE(sum_ms, update_ms);
}

TEST(PolygonMapUnitTest, MergeVersionsAndChangedCells) {
  MappingConfig config;
  config.max_range_m = 100;
  PolygonMap map(config);
  std::mt19937 rng(5);
  const auto first = floorPatch(0.05, 0, rng);
  const Pose above(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0));  // points are in W
  const UpdateStats s1 = map.integrate(Keyframe{1, above, first, {}, 0});
  EXPECT_EQ(map.version(), 1u);
  EXPECT_EQ(s1.added, 100u);  // 10 x 10 cells of 10 cm
  EXPECT_EQ(map.polygonCount(), 100u);
  EXPECT_EQ(map.changedSince(0).size(), map.cells().size());
  EXPECT_TRUE(map.changedSince(1).empty());
  for (const auto& [key, cell] : map.cells()) {
    for (const auto& p : cell.polygons) EXPECT_EQ(p.label, Label::kLevel);  // 5 cm up: not ground
  }
  // The same floor again: polygons merge (support adds up), ids stay.
  const uint64_t some_id = map.cells().begin()->second.polygons.front().id;
  const CellKey some_key = map.cells().begin()->first;
  const auto second = floorPatch(0.05, 0, rng);
  const UpdateStats s2 = map.integrate(Keyframe{2, above, second, {}, 0});
  EXPECT_EQ(s2.merged, 100u);
  EXPECT_EQ(map.polygonCount(), 100u);
  EXPECT_EQ(map.cell(some_key)->polygons.front().id, some_id);
  EXPECT_GT(map.cell(some_key)->polygons.front().support, 150);
  // A new patch next to it only changes its own cells (and their neighbours' labels).
  const auto third = floorPatch(0.05, 1.0, rng);
  map.integrate(Keyframe{3, above, third, {}, 0});
  EXPECT_EQ(map.changedSince(2).size(), 100u);
  EXPECT_EQ(map.polygonCount(), 200u);
  EXPECT_GT(map.surfelCount(), 200u * 20);  // about 25 surfels of 2 cm per 10 cm cell
}

TEST(PolygonMapUnitTest, GroundSeedsAndLonePolygons) {
  MappingConfig config;
  config.max_range_m = 100;
  PolygonMap map(config);
  std::mt19937 rng(6);
  auto points = floorPatch(0.005, 0, rng);
  // A lone speck far away: a single cell of points.
  std::normal_distribution<double> g(0, 0.001);
  for (double x = 5.01; x < 5.09; x += 0.01) {
    for (double y = 5.01; y < 5.09; y += 0.01) points.emplace_back(x, y, 0.55 + g(rng));
  }
  const UpdateStats s = map.integrate(Keyframe{1, Pose(), points, {}, 0});
  EXPECT_EQ(s.removed_lone, 1u);
  EXPECT_EQ(map.polygonCount(), 100u);
  for (const auto& [key, cell] : map.cells()) {
    for (const auto& p : cell.polygons) EXPECT_EQ(p.label, Label::kGround);
  }
}

TEST(PolygonMapUnitTest, FloorOnACellBoundaryIsNotDoubled) {
  MappingConfig config;
  config.max_range_m = 100;
  PolygonMap map(config);
  std::mt19937 rng(7);
  const auto points = floorPatch(0.0, 0, rng, 0.004);  // noise puts points in both z layers
  const UpdateStats s = map.integrate(Keyframe{1, Pose(), points, {}, 0});
  EXPECT_GT(s.removed_duplicates, 0u);
  EXPECT_LE(map.polygonCount(), 105u);
}

}  // namespace
}  // namespace flatland::mapping
