// The global polygonal semantic map (JFR 2009 section 5): cells of one global grid, each with
// up to n_poly labelled convex polygons and surfel-style sampled points, grown keyframe by
// keyframe (local model, merge, refinement, labels), versioned so that the cells changed
// since any version are cheap to list. Single-threaded: one owner (the mapper); readers get
// copies or snapshots.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/cell_key.h"
#include "core/convex_polygon.h"
#include "core/image.h"
#include "core/label.h"
#include "core/pose.h"
#include "mapping/label_graph.h"
#include "mapping/local_model.h"
#include "mapping/map_cell.h"
#include "mapping/mapping_config.h"

namespace flatland::mapping {

// One keyframe as the mapper receives it: an organized (width > 0) or unorganized cloud in
// its camera frame C and the camera pose.
struct Keyframe {
  uint64_t id = 0;
  Pose T_W_C;
  std::span<const Eigen::Vector3f> points_C;
  std::span<const Rgb8> colors;  // empty or one per point
  int width = 0;                 // row length of an organized cloud, 0 if unorganized
};

// Wall time of each step of one update (steady clock), for benchmarks and profiles.
struct UpdateTimes {
  double decompose_ms = 0, local_model_ms = 0, merge_ms = 0, refine_ms = 0, points_ms = 0,
         labels_ms = 0;
  // The steps in order, each with its field's name, for reports that go over all of them.
  constexpr std::array<std::pair<const char*, double>, 6> steps() const {
    return {{{"decompose_ms", decompose_ms},
             {"local_model_ms", local_model_ms},
             {"merge_ms", merge_ms},
             {"refine_ms", refine_ms},
             {"points_ms", points_ms},
             {"labels_ms", labels_ms}}};
  }
};

struct UpdateStats {
  size_t local_polygons = 0, merged = 0, added = 0, replaced = 0;
  size_t removed_lone = 0, removed_duplicates = 0, relabelled = 0;
  size_t cells_changed = 0;
  UpdateTimes times;
};

// The keyframe's points the map uses, in W, grouped by cell: those within max_range_m,
// organized clouds subsampled by point_stride except in cells the subsampling leaves fewer
// than densify_below_points (far or oblique surfaces, whose planes need every pixel) or more
// than thin_above_points (near ones, whose planes need far fewer: half the stride there).
CellDecomposition decomposeKeyframe(const Keyframe& keyframe, const MappingConfig& config);

class PolygonMap {
 public:
  explicit PolygonMap(const MappingConfig& config);

  // Integrates one keyframe (Algorithm 1, section 5.3 merge and refinement, section 5.4
  // labels, section 5.5 points) as map version version() + 1.
  UpdateStats integrate(const Keyframe& keyframe);

  uint64_t version() const { return version_; }
  const MappingConfig& config() const { return config_; }
  const CellMap& cells() const { return cells_; }
  const MapCell* cell(const CellKey& key) const;
  // Cells whose content changed after `since` (including cells that became empty).
  std::vector<CellKey> changedSince(uint64_t since) const;
  size_t polygonCount() const;
  size_t surfelCount() const;
  // Heap bytes the map holds (cells, polygons with their vertices, surfels, change log), for
  // the memory figures of JFR 2009 (about 50 MB per 3000 frames).
  size_t memoryBytes() const;
  const std::vector<StairsFlight>& stairs() const { return labels_.stairs(); }

  // The refined view of section 5.3: every 2x2x2 block of cells whose polygons are mutually
  // similar becomes one "super" polygon. Returns all polygons of that view. (In
  // map_refinement.cpp, with refine() and removeBoundaryGhosts().)
  std::vector<MapPolygon> refinedPolygons() const;

  // Loop closure moved keyframes: the polygons and points anchored to each keyframe of
  // `corrections` (id -> T_W'_W, new world pose times old inverse) are moved and merged again
  // into the cells they now fall in, then refined and relabelled, as map version version() + 1;
  // the cells they left and reached are ordinary changed cells. (In map_repose.cpp, with
  // insertSurfel().)
  UpdateStats repose(const std::unordered_map<uint64_t, Pose>& corrections);

  // Replaces the whole content (map files, the journal): cells, version, and the next polygon
  // id (0: one past the largest).
  void restore(CellMap cells, uint64_t version, uint64_t next_polygon_id = 0);
  uint64_t nextPolygonId() const { return next_polygon_id_; }

 private:
  bool similar(const ConvexPolygon& a, const ConvexPolygon& b) const;
  void touch(const CellKey& key, MapCell& cell);
  // Merges `candidate` into cell `key`: into a similar polygon, else added, else it replaces
  // the weakest when it has more support; added or replacing, it gets the next polygon id.
  void merge(const CellKey& key, MapPolygon candidate, UpdateStats& stats);
  // Section 5.3's refinement of the cells an update touched: lone polygons, duplicates and
  // cell-boundary ghosts removed (map_refinement.cpp).
  void refine(const std::vector<CellKey>& updated, UpdateStats& stats);
  void removeBoundaryGhosts(const CellKey& key, MapCell& cell, UpdateStats& stats);
  // Brings the labels up to date after the polygons of `changed` cells changed.
  void relabel(std::span<const CellKey> changed, UpdateStats& stats);
  void addSurfels(const CellDecomposition& cells, uint64_t keyframe_id);
  // Adds a whole surfel (a re-posed one) to the cell and point cell its position falls in
  // (map_repose.cpp).
  void insertSurfel(const Surfel& surfel);
  // The point cell of a point at `offset_in_cell_m` from its map cell's minimum corner.
  uint8_t subcellIndex(const Eigen::Vector3f& offset_in_cell_m) const {
    const int per_axis = point_cells_per_axis_;
    const Eigen::Vector3f local = offset_in_cell_m * inverse_point_cell_size_;
    const int sx = std::clamp(static_cast<int>(local.x()), 0, per_axis - 1);
    const int sy = std::clamp(static_cast<int>(local.y()), 0, per_axis - 1);
    const int sz = std::clamp(static_cast<int>(local.z()), 0, per_axis - 1);
    return static_cast<uint8_t>((sz * per_axis + sy) * per_axis + sx);
  }
  void compactChangeLog();

  MappingConfig config_;
  double merge_cos_;  // cosine of merge_angle_deg: similar normals have a larger dot product
  int point_cells_per_axis_;       // surfel cells along a map cell's side
  float inverse_point_cell_size_;  // 1 / hybrid.point_cell_size_m
  LocalModelBuilder local_builder_;
  CellMap cells_;
  std::vector<std::pair<uint64_t, CellKey>> change_log_;  // (version, cell), by version
  LabelGraph labels_;
  uint64_t version_ = 0;
  uint64_t next_polygon_id_ = 1;
};

// A cell as it was at one map version, shared by what reads that version (the streamer, the
// journal's writer) while the mapper goes on; null: the cell is gone.
using CellSnapshot = std::pair<CellKey, std::shared_ptr<const MapCell>>;
// Copies of the cells `map` changed after version `since` (all of them for 0).
std::vector<CellSnapshot> changedCells(const PolygonMap& map, uint64_t since);

}  // namespace flatland::mapping
