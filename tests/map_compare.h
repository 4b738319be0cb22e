// Checks that two maps are the same map: versions, cells, and in every cell the same polygons
// (id, label, support, anchor, vertices) and surfels, in order.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>

#include "mapping/polygon_map.h"

namespace flatland::testing {

inline void expectSameMap(const mapping::PolygonMap& expected, const mapping::PolygonMap& actual) {
  EXPECT_EQ(expected.version(), actual.version());
  EXPECT_EQ(expected.nextPolygonId(), actual.nextPolygonId());
  ASSERT_EQ(expected.cells().size(), actual.cells().size());
  for (const auto& [key, cell] : expected.cells()) {
    SCOPED_TRACE("cell " + std::to_string(key.x) + " " + std::to_string(key.y) + " " +
                 std::to_string(key.z));
    const mapping::MapCell* other = actual.cell(key);
    ASSERT_NE(other, nullptr);
    EXPECT_EQ(cell.version, other->version);
    ASSERT_EQ(cell.polygons.size(), other->polygons.size());
    for (size_t i = 0; i < cell.polygons.size(); ++i) {
      const mapping::MapPolygon &p = cell.polygons[i], &q = other->polygons[i];
      EXPECT_EQ(p.id, q.id);
      EXPECT_EQ(p.label, q.label);
      EXPECT_EQ(p.support, q.support);
      EXPECT_EQ(p.keyframe_id, q.keyframe_id);
      const auto &pv = p.polygon.vertices3d(), &qv = q.polygon.vertices3d();
      ASSERT_EQ(pv.size(), qv.size());
      for (const auto& v : pv) {  // the hull may start at another vertex after a reload
        double nearest = 1e9;
        for (const auto& w : qv) nearest = std::min(nearest, (v - w).norm());
        EXPECT_LT(nearest, 1e-9);
      }
    }
    ASSERT_EQ(cell.surfels.size(), other->surfels.size());
    for (size_t i = 0; i < cell.surfels.size(); ++i) {
      EXPECT_EQ(cell.surfels[i].position_W, other->surfels[i].position_W);
      EXPECT_EQ(cell.surfels[i].count, other->surfels[i].count);
      EXPECT_EQ(cell.surfels[i].keyframe_id, other->surfels[i].keyframe_id);
    }
  }
}

// Checks that the map's labels and flights, kept up to date update by update, are those that
// labelling its whole content afresh gives.
inline void expectLabelsOfAFreshLabelling(const mapping::PolygonMap& map) {
  mapping::PolygonMap fresh(map.config());
  fresh.restore(map.cells(), map.version(), map.nextPolygonId());
  size_t polygons = 0, different = 0;
  for (const auto& [key, cell] : map.cells()) {
    const mapping::MapCell* other = fresh.cell(key);
    ASSERT_NE(other, nullptr);
    ASSERT_EQ(cell.polygons.size(), other->polygons.size());
    for (size_t i = 0; i < cell.polygons.size(); ++i) {
      ++polygons;
      if (cell.polygons[i].label != other->polygons[i].label) ++different;
    }
  }
  EXPECT_EQ(different, 0u) << "of " << polygons << " polygons at map version " << map.version();
  ASSERT_EQ(map.stairs().size(), fresh.stairs().size());
  for (size_t f = 0; f < map.stairs().size(); ++f) {
    EXPECT_EQ(map.stairs()[f].tread_ids, fresh.stairs()[f].tread_ids);
    EXPECT_EQ(map.stairs()[f].steps, fresh.stairs()[f].steps);
    EXPECT_NEAR(map.stairs()[f].rise_m, fresh.stairs()[f].rise_m, 1e-9);
    EXPECT_NEAR(map.stairs()[f].run_m, fresh.stairs()[f].run_m, 1e-9);
  }
}

}  // namespace flatland::testing
