// What the map holds per cell of its grid: labelled convex polygons and surfel-style points.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/cell_key.h"
#include "core/convex_polygon.h"
#include "core/label.h"

namespace flatland::mapping {

struct MapPolygon {
  uint64_t id = 0;        // stable across merges
  ConvexPolygon polygon;  // in W
  int64_t support = 0;    // inliers accumulated over merges
  Label label = Label::kUnknown;
  uint64_t version = 0;      // map version of its last change
  uint64_t keyframe_id = 0;  // the keyframe it is anchored to
};

// An accumulated point of the hybrid model: running means per point cell (Henry et al.).
struct Surfel {
  Eigen::Vector3f position_W = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal_W = Eigen::Vector3f::Zero();  // zero when unknown
  Eigen::Vector3f color = Eigen::Vector3f::Zero();     // RGB in [0, 255]
  uint32_t count = 0;
  uint32_t keyframe_id = 0;  // the keyframe that first saw it (keyframe ids are frame indices)
  uint8_t subcell = 0;       // index of its point cell inside the map cell
};

struct MapCell {
  std::vector<MapPolygon> polygons;
  std::vector<Surfel> surfels;
  uint64_t version = 0;  // map version of its last change (polygons, labels or points)
  bool empty() const { return polygons.empty() && surfels.empty(); }
};

using CellMap = std::unordered_map<CellKey, MapCell, CellKeyHash>;

struct StairsFlight {
  std::vector<uint64_t> tread_ids;  // bottom to top
  int steps = 0;
  double rise_m = 0, run_m = 0;
};

}  // namespace flatland::mapping
