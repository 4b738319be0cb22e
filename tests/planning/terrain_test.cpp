#include "planning/terrain.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "terrain_maps.h"
#include "test_data.h"

namespace flatland::planning {
namespace {

RobotProfile rhex() {
  auto robot = loadRobotProfile(flatland::testing::sourcePath("config/robots/rhex.yaml"));
  EXPECT_TRUE(robot.ok()) << robot.status();
  return *robot;
}

using testing::slab;

// A vertical wall along x = x0 from y0 to y1, from z0 to z1.
TerrainPolygon wallAtX(uint64_t id, double x0, double y0, double y1, double z0, double z1) {
  const std::vector<Eigen::Vector3d> corners = {
      {x0, y0, z0}, {x0, y1, z0}, {x0, y1, z1}, {x0, y0, z1}};
  return {id, Label::kVertical,
          *ConvexPolygon::fromPoints(Plane::throughPoint(Eigen::Vector3d::UnitX(), corners[0]),
                                     corners)};
}

const ColumnSurface& surfaceAt(const Decomposition& d, double x, double y, int index = 0) {
  const auto cell = d.grid.cellAt({x, y});
  EXPECT_TRUE(cell);
  const auto column = d.grid.column(cell->ix, cell->iy);
  EXPECT_GT(column.size(), static_cast<size_t>(index)) << "at " << x << ", " << y;
  return column[index];
}

TEST(RobotProfileTest, LoadsTheRhexProfile) {
  const RobotProfile robot = rhex();
  EXPECT_EQ(robot.name, "rhex");
  EXPECT_EQ(robot.gaits.size(), 5u);
  ASSERT_NE(robot.find(Gait::kStairClimb), nullptr);
  EXPECT_TRUE(robot.find(Gait::kStairClimb)->allows(Label::kStairs));
  ASSERT_NE(robot.cheapestOn(Label::kGround), nullptr);
  EXPECT_EQ(robot.cheapestOn(Label::kGround)->gait(), Gait::kFastWalk);
  EXPECT_EQ(robot.cheapestOn(Label::kUnknown)->gait(), Gait::kSlowWalk);
  EXPECT_EQ(robot.cheapestOn(Label::kVertical), nullptr);
}

TEST(RobotProfileTest, BadProfilesNameTheKey) {
  const auto path = std::filesystem::temp_directory_path() / "flatland_bad_robot.yaml";
  auto errorOf = [&](const std::string& text) {
    std::ofstream(path) << text;
    return loadRobotProfile(path.string()).status().message();
  };
  EXPECT_NE(
      errorOf("name: r\ngaits:\n  - {name: moonwalk, labels: [ground]}\n").find("gaits[0].name"),
      std::string::npos);
  EXPECT_NE(errorOf("name: r\ngaits:\n  - {name: fast_walk, labels: [lava]}\n").find("lava"),
            std::string::npos);
  EXPECT_NE(errorOf("name: r\ngaits:\n  - {name: fast_walk}\n  - {name: fast_walk}\n")
                .find("listed twice"),
            std::string::npos);
  EXPECT_NE(errorOf("name: r\nheight: 0.3\ngaits:\n  - {name: fast_walk}\n").find("height_m"),
            std::string::npos);  // unknown key, with the nearest one
  EXPECT_NE(errorOf("name: r\nwidth_m: -1\ngaits:\n  - {name: fast_walk}\n").find("width_m"),
            std::string::npos);
  EXPECT_NE(errorOf("name: r\n").find("at least one gait"), std::string::npos);
  std::filesystem::remove(path);
}

// A 4 m x 4 m floor with a wall, a low overhang (0.35 m), a table-like platform 0.51 m up
// (the floor continues under it) and two 0.17 m stair treads leading up to it.
std::vector<TerrainPolygon> scene() {
  std::vector<TerrainPolygon> p;
  p.push_back(slab(1, Label::kGround, 0, 0, 4, 4, 0));
  p.push_back(wallAtX(2, 1.025, 0.0, 1.0, 0, 2));             // through a column centre
  p.push_back(slab(3, Label::kLevel, 2.5, 0, 3.5, 1, 0.35));  // overhang underside
  p.push_back(slab(4, Label::kLevel, 0, 3, 1, 4, 0.51));      // platform top
  for (int k = 1; k <= 2; ++k)  // treads down from the platform: x 1.0-1.3 at 0.34, 1.3-1.6 at 0.17
    p.push_back(
        slab(10 + k, Label::kStairs, 1.0 + 0.3 * (2 - k), 3, 1.0 + 0.3 * (3 - k), 4, 0.17 * k));
  return p;
}

TEST(TerrainTest, ColumnsCeilingsAndStandability) {
  RobotProfile robot = rhex();
  const Decomposition d = decompose(scene(), robot, 0.05);
  // Open floor: one surface, open sky.
  EXPECT_NEAR(surfaceAt(d, 0.5, 0.5).z_m, 0, 1e-6);
  EXPECT_TRUE(std::isinf(surfaceAt(d, 0.5, 0.5).ceiling_m));
  EXPECT_GE(surfaceAt(d, 0.5, 0.5).region, 0);
  // The wall stands in its column: the floor there has no clearance.
  EXPECT_LT(surfaceAt(d, 1.025, 0.5).clearance(), 0.01);
  EXPECT_LT(surfaceAt(d, 1.025, 0.5).region, 0);
  // Under the overhang: 0.35 m of clearance, enough for this robot (0.30 m) only.
  const ColumnSurface& under = surfaceAt(d, 3.0, 0.5);
  EXPECT_NEAR(under.clearance(), 0.35, 1e-5);
  EXPECT_TRUE(standable(under, robot));
  robot.height_m = 0.5;
  EXPECT_FALSE(standable(under, robot));
  const Decomposition tall = decompose(scene(), robot, 0.05);
  EXPECT_LT(surfaceAt(tall, 3.0, 0.5).region, 0);
  EXPECT_GE(surfaceAt(tall, 2.0, 0.5).region, 0);
}

TEST(TerrainTest, RegionsAndAdjacency) {
  const Decomposition d = decompose(scene(), rhex(), 0.05);
  const int floor = surfaceAt(d, 0.5, 0.5).region;
  const int platform = surfaceAt(d, 0.5, 3.5, 1).region;  // above the floor polygon
  const int stairs = surfaceAt(d, 1.15, 3.5, 1).region;
  ASSERT_GE(floor, 0);
  ASSERT_GE(platform, 0);
  ASSERT_GE(stairs, 0);
  EXPECT_NE(floor, platform);
  EXPECT_EQ(d.regions[floor].label, Label::kGround);
  EXPECT_EQ(d.regions[platform].label, Label::kLevel);
  EXPECT_EQ(d.regions[stairs].label, Label::kStairs);
  EXPECT_EQ(surfaceAt(d, 1.45, 3.5, 1).region, stairs);  // both treads: one region
  // The floor under the overhang differs only by its upper surface: aggregated into the floor.
  EXPECT_EQ(surfaceAt(d, 3.0, 0.5).region, floor);
  EXPECT_TRUE(d.regions[floor].under_ceiling);
  // Stairs join floor and platform; floor and platform do not touch (0.51 m apart).
  auto adjacent = [&](int a, int b) {
    const auto& n = d.regions[a].neighbours;
    return std::find(n.begin(), n.end(), b) != n.end();
  };
  EXPECT_TRUE(adjacent(stairs, floor));
  EXPECT_TRUE(adjacent(floor, stairs));
  EXPECT_TRUE(adjacent(stairs, platform));
  EXPECT_FALSE(adjacent(floor, platform));
  EXPECT_EQ(d.regionAt({0.5, 3.5, 0.5}, 0.05), platform);
  EXPECT_EQ(d.regionAt({0.5, 3.5, 0.0}, 0.05), floor);  // under the table, 0.51 m of clearance
  EXPECT_EQ(d.regionAt({1.45, 3.5, 0.0}, 0.05), -1);    // under the lower tread: 0.17 m
  EXPECT_NEAR(d.regions[platform].area_m2, 1.0, 0.1);
}

TEST(TerrainTest, TreadsWithAnUnseenRiserBetweenThemAreOneFlight) {
  // Two treads 0.17 m apart with 10 cm (2 cells) of nothing mapped between them, and a third
  // beyond 25 cm (5 cells) of nothing: the first two are one stairs region, the third is not.
  const std::vector<TerrainPolygon> polygons = {slab(1, Label::kGround, -1, -1, 0, 1, 0),
                                                slab(2, Label::kStairs, 0, -1, 0.25, 1, 0.17),
                                                slab(3, Label::kStairs, 0.35, -1, 0.6, 1, 0.34),
                                                slab(4, Label::kStairs, 0.85, -1, 1.1, 1, 0.51)};
  const Decomposition d = decompose(polygons, rhex(), 0.05);
  const int first = surfaceAt(d, 0.1, 0).region, second = surfaceAt(d, 0.5, 0).region;
  ASSERT_GE(first, 0);
  EXPECT_EQ(second, first);
  EXPECT_NE(surfaceAt(d, 1.0, 0).region, first) << "a gap wider than a riser was bridged";
}

// The map's polygons are the hulls of the points in their 10 cm cells, a few millimetres
// inside the edges they share. With column centres on those seams (the grid's origin set by a
// patch at -0.025), a floor of such cells still has a surface in every column, and grows by
// no more than the seam: the column centred 5 cm past its edge stays empty.
TEST(TerrainTest, AFloorOfMapCellsHasNoHolesAlongTheirSeams) {
  constexpr double kInset_m = 0.002, kCell_m = 0.1;
  std::vector<TerrainPolygon> polygons = {slab(1, Label::kGround, -0.025, -0.025, 0, 0, 0)};
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      polygons.push_back(slab(polygons.size() + 1, Label::kGround, i * kCell_m + kInset_m,
                              j * kCell_m + kInset_m, (i + 1) * kCell_m - kInset_m,
                              (j + 1) * kCell_m - kInset_m, 0));
    }
  }
  const Decomposition d = decompose(polygons, rhex(), 0.05);
  int holes = 0;
  for (double x = 0.05; x < 1.96; x += 0.05) {
    for (double y = 0.05; y < 1.96; y += 0.05) {
      const auto cell = d.grid.cellAt({x, y});
      ASSERT_TRUE(cell);
      if (d.grid.column(cell->ix, cell->iy).empty()) ++holes;
    }
  }
  EXPECT_EQ(holes, 0);
  const auto past = d.grid.cellAt({2.05, 1.0});
  ASSERT_TRUE(past);
  EXPECT_TRUE(d.grid.column(past->ix, past->iy).empty());
}

TEST(TerrainTest, EmptyAndAbsurdInput) {
  const Decomposition empty = decompose({}, rhex(), 0.05);
  EXPECT_EQ(empty.grid.nx(), 0);
  EXPECT_TRUE(empty.regions.empty());
  EXPECT_EQ(empty.regionAt({0, 0, 0}, 1), -1);
  // A polygon a thousand kilometres away does not allocate a continent of grid.
  std::vector<TerrainPolygon> far = scene();
  far.push_back(slab(99, Label::kGround, 1e6, 1e6, 1e6 + 1, 1e6 + 1, 0));
  const Decomposition d = decompose(far, rhex(), 0.05);
  EXPECT_LE(static_cast<size_t>(d.grid.nx()) * d.grid.ny(), size_t{4000} * 4000);
  EXPECT_GE(surfaceAt(d, 0.5, 0.5).region, 0);
}

}  // namespace
}  // namespace flatland::planning
