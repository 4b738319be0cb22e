#include "mapping/label_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

namespace flatland::mapping {
namespace {

constexpr double kCellM = 0.1;

// A horizontal square filling most of cell (x, y) at height z_m, or a vertical one facing -x.
MapPolygon square(uint64_t id, int64_t x, int32_t y, double z_m, bool vertical = false) {
  const double x0 = static_cast<double>(x) * kCellM + 0.005, y0 = y * kCellM + 0.005, side = 0.09;
  std::vector<Eigen::Vector3d> corners;
  if (vertical) {
    for (const auto& [dy, dz] : {std::pair{0.0, 0.0}, {side, 0.0}, {side, side}, {0.0, side}})
      corners.emplace_back(x0, y0 + dy, z_m + dz);
  } else {
    for (const auto& [dx, dy] : {std::pair{0.0, 0.0}, {side, 0.0}, {side, side}, {0.0, side}})
      corners.emplace_back(x0 + dx, y0 + dy, z_m);
  }
  const Eigen::Vector3d normal = vertical ? Eigen::Vector3d(-Eigen::Vector3d::UnitX())
                                          : Eigen::Vector3d(Eigen::Vector3d::UnitZ());
  auto polygon = ConvexPolygon::fromPoints(Plane::throughPoint(normal, corners[0]), corners);
  EXPECT_TRUE(polygon.ok()) << polygon.status();
  return MapPolygon{id, std::move(polygon).value(), 100, Label::kUnknown, 0, 0};
}

// The scene's polygons by cell: a floor whose first two cells are its only ground seeds
// (within 2 cm of z = 0) and whose other cells are 1.8 cm higher, four treads 17 cm apart,
// each a row of cells, a landing, and risers in front of the treads; `x0` cells along x.
std::map<CellKey, MapPolygon> scene(int32_t x0 = 0) {
  std::map<CellKey, MapPolygon> polygons;
  uint64_t id = 1;
  auto add = [&](int32_t x, int32_t y, double z_m, bool vertical = false) {
    const double centroid_z_m = z_m + (vertical ? 0.045 : 0);
    const auto z_cell = static_cast<int32_t>(std::floor(centroid_z_m / kCellM));
    polygons.emplace(CellKey{x0 + x, y, z_cell}, square(id++, int64_t{x0} + x, y, z_m, vertical));
  };
  for (int32_t x = 0; x < 4; ++x)
    for (int32_t y = 0; y < 8; ++y) add(x, y, x == 0 && y < 2 ? 0.012 : 0.03);
  for (int32_t step = 1; step <= 4; ++step) {
    for (int32_t y = 0; y < 8; ++y) {
      add(3 + step, y, 0.03 + 0.17 * step);
      add(3 + step, y, 0.03 + 0.17 * step - 0.12, true);
    }
  }
  for (int32_t x = 8; x < 16; ++x)
    for (int32_t y = 0; y < 8; ++y) add(x, y, 0.03 + 0.17 * 5);
  return polygons;
}

void setLabels(const std::vector<LabelChange>& changes, CellMap& cells) {
  for (const LabelChange& change : changes) {
    for (MapPolygon& p : cells.at(change.cell).polygons) {
      if (p.id == change.polygon_id) p.label = change.label;
    }
  }
}

// Labels and flights of `cells` labelled afresh.
std::pair<std::map<uint64_t, Label>, std::vector<StairsFlight>> freshLabels(
    CellMap cells, const MappingConfig& config = {}) {
  LabelGraph graph{config};
  std::vector<CellKey> all;
  for (const auto& [key, cell] : cells) all.push_back(key);
  setLabels(graph.update(cells, all), cells);
  std::map<uint64_t, Label> labels;
  for (const auto& [key, cell] : cells)
    for (const MapPolygon& p : cell.polygons) labels[p.id] = p.label;
  return {labels, graph.stairs()};
}

void expectTheSceneLabels(int32_t x0) {
  CellMap cells;
  for (auto& [key, polygon] : scene(x0)) cells[key].polygons.push_back(polygon);
  const auto [labels, flights] = freshLabels(cells);
  std::map<Label, int> count;
  for (const auto& [id, label] : labels) ++count[label];
  EXPECT_EQ(count[Label::kGround], 32);
  EXPECT_EQ(count[Label::kStairs], 64);  // treads and risers
  EXPECT_EQ(count[Label::kLevel], 64);   // the landing
  ASSERT_EQ(flights.size(), 1u);
  EXPECT_EQ(flights[0].steps, 5);
  // From the floor's mean height (2 of its 32 cells at 1.2 cm, the rest at 3 cm) to the landing.
  EXPECT_NEAR(flights[0].rise_m, (0.88 - (2 * 0.012 + 30 * 0.03) / 32) / 5, 1e-9);
  EXPECT_NEAR(flights[0].run_m, kCellM, 1e-6);
}

TEST(LabelGraphTest, TheSceneHasGroundStairsAndALanding) { expectTheSceneLabels(0); }

// Cells are found by their packed keys within the packable range, and by a hash map beyond it,
// where packed keys repeat: a scene across its edge, or far beyond it, is labelled the same.
TEST(LabelGraphTest, CellsBeyondThePackableRangeAreLabelledTheSame) {
  expectTheSceneLabels(CellKey::kMaxAbsCoordinate - 5);
  expectTheSceneLabels(3 * CellKey::kMaxAbsCoordinate);
}

// Polygons come, go and change (more support, up to 2 cm up or down), a few cells an update:
// floors lose their seeds and regain them, treads and the landing split and join. After every
// update the labels and flights are those of labelling the map afresh. With the defaults, and
// with a ground wave that reaches farther than level regions join.
class LabelGraphUpdateTest : public ::testing::TestWithParam<double> {};

TEST_P(LabelGraphUpdateTest, UpdatesGiveTheLabelsOfAFreshLabelling) {
  MappingConfig config;
  config.labels.ground_grow_distance_m = GetParam();
  const std::map<CellKey, MapPolygon> all = scene();
  std::vector<CellKey> keys;
  for (const auto& [key, polygon] : all) keys.push_back(key);
  CellMap cells;
  for (const auto& [key, polygon] : all) cells[key].polygons.push_back(polygon);
  LabelGraph graph{config};
  setLabels(graph.update(cells, keys), cells);

  std::mt19937 rng(7);
  uint64_t next_id = 1000;
  std::set<Label> seen;
  size_t flight_changes = 0;
  int last_steps = graph.stairs().empty() ? 0 : graph.stairs()[0].steps;
  for (int update = 0; update < 400; ++update) {
    std::vector<CellKey> changed;
    const int cells_changed = 1 + static_cast<int>(rng() % 6);
    for (int c = 0; c < cells_changed; ++c) {
      const CellKey key = keys[rng() % keys.size()];
      std::vector<MapPolygon>& polygons = cells[key].polygons;
      const MapPolygon& original = all.at(key);
      switch (rng() % 3) {
        case 0:  // gone, or back with a new id
          if (polygons.empty()) {
            polygons.push_back(original);
            polygons.back().id = next_id++;
          } else {
            polygons.clear();
          }
          break;
        case 1:  // merged: more support, and moved
          if (!polygons.empty()) {
            const double dz_m = 0.01 * (static_cast<double>(rng() % 5) - 2.0);
            const bool vertical = std::abs(original.polygon.plane().normal().z()) < 0.5;
            MapPolygon moved = square(
                polygons[0].id, key.x, key.y,
                original.polygon.centroid().z() - (vertical ? 0.045 : 0) + (vertical ? 0 : dz_m),
                vertical);
            moved.support = polygons[0].support + 10;
            moved.label = polygons[0].label;
            polygons[0] = std::move(moved);
          }
          break;
        default:  // touched, polygons unchanged (points only)
          break;
      }
      changed.push_back(key);
    }
    setLabels(graph.update(cells, changed), cells);
    const auto [expected, flights] = freshLabels(cells, config);
    SCOPED_TRACE("update " + std::to_string(update));
    for (const auto& [key, cell] : cells) {
      for (const MapPolygon& p : cell.polygons) {
        ASSERT_EQ(p.label, expected.at(p.id)) << "polygon " << p.id;
        seen.insert(p.label);
      }
    }
    ASSERT_EQ(graph.stairs().size(), flights.size());
    for (size_t f = 0; f < flights.size(); ++f) {
      EXPECT_EQ(graph.stairs()[f].tread_ids, flights[f].tread_ids);
      EXPECT_EQ(graph.stairs()[f].steps, flights[f].steps);
      EXPECT_NEAR(graph.stairs()[f].rise_m, flights[f].rise_m, 1e-9);
      EXPECT_NEAR(graph.stairs()[f].run_m, flights[f].run_m, 1e-9);
    }
    const int steps = flights.empty() ? 0 : flights[0].steps;
    flight_changes += steps != last_steps;
    last_steps = steps;
  }
  // The updates did change the labels of every kind, and the flight.
  EXPECT_EQ(seen,
            (std::set<Label>{Label::kGround, Label::kLevel, Label::kVertical, Label::kStairs}));
  EXPECT_GT(flight_changes, 5u);
}

INSTANTIATE_TEST_SUITE_P(GroundGrowDistance, LabelGraphUpdateTest, ::testing::Values(0.02, 0.04));

}  // namespace
}  // namespace flatland::mapping
