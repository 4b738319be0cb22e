// Checks that a client's map replica equals the server's map: every polygon by id, with its
// label, every vertex within half a quantisation step per axis, and the same cells.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <vector>

#include "mapping/polygon_map.h"
#include "protocol/map_replica.h"

namespace flatland::testing {

// Half a lattice step per axis, plus float rounding.
inline bool withinHalfStep(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double step) {
  return ((a - b).cwiseAbs().array() <= 0.5 * step + 1e-4).all();
}

inline bool nearSome(const Eigen::Vector3f& v, const std::vector<Eigen::Vector3f>& set,
                     double step) {
  return std::any_of(set.begin(), set.end(),
                     [&](const auto& w) { return withinHalfStep(v, w, step); });
}

// For a replica streamed in the schematic view (every polygon, no points).
inline void expectReplicaEqualsMap(const protocol::MapReplica& replica,
                                   const mapping::PolygonMap& map, double step) {
  std::map<uint32_t, const protocol::WirePolygon*> got;
  for (const auto* polygon : replica.polygons()) got[polygon->id] = polygon;
  size_t expected = 0, cells_with_polygons = 0;
  for (const auto& [key, cell] : map.cells()) {
    if (!cell.polygons.empty()) ++cells_with_polygons;
    for (const auto& polygon : cell.polygons) {
      ++expected;
      const auto it = got.find(static_cast<uint32_t>(polygon.id));
      ASSERT_NE(it, got.end()) << "polygon " << polygon.id << " missing from the replica";
      EXPECT_EQ(it->second->label, polygon.label);
      std::vector<Eigen::Vector3f> original;
      for (const auto& v : polygon.polygon.vertices3d()) original.push_back(v.cast<float>());
      for (const auto& v : original) EXPECT_TRUE(nearSome(v, it->second->vertices_W, step));
      for (const auto& v : it->second->vertices_W) EXPECT_TRUE(nearSome(v, original, step));
    }
  }
  EXPECT_EQ(got.size(), expected);
  EXPECT_EQ(replica.cellCount(), cells_with_polygons);
}

}  // namespace flatland::testing
