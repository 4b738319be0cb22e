// The local model of one keyframe (JFR 2009 Algorithm 1): its registered points decomposed
// into grid cells of `cell_size_m` (the one global grid of W), up to `n_poly` planes per cell
// found with RMSAC, each turned into the convex hull of its projected inliers (traced to
// within hull_tolerance_m in linear time, then simplified to it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "core/cell_key.h"
#include "core/convex_polygon.h"
#include "core/flat_index.h"
#include "core/image.h"
#include "core/rmsac.h"
#include "mapping/mapping_config.h"

namespace flatland::mapping {

struct LocalPolygon {
  CellKey cell;
  ConvexPolygon polygon;  // in W
  int64_t support = 0;    // inlier count (of the inliers that count, see CellDecomposition)
};

// The points of one keyframe grouped by cell, in flat arrays: points_W sorted by cell key,
// cell i owning points [offsets[i], offsets[i + 1]).
struct CellDecomposition {
  std::vector<CellKey> cells;
  std::vector<uint32_t> offsets;
  std::vector<Eigen::Vector3f> points_W;
  std::vector<Rgb8> colors;  // parallel to points_W, empty when the cloud has none
  // Parallel to points_W, empty when every point counts once: what each point adds to a
  // polygon's support, the subsampling grid's pixels it stands for. 1 on the grid, 0 for
  // pixels taken between the grid's (to fit far planes), 4 for the pixels a dense cell keeps
  // of every other grid row and column; so support measures area at one density, near or far.
  std::vector<uint8_t> support_weight;
};

// Groups finite points into cells (non-finite ones are skipped); `support_weight` is empty or
// one per point.
CellDecomposition decompose(std::span<const Eigen::Vector3f> points_W, std::span<const Rgb8> colors,
                            double cell_size_m, std::span<const uint8_t> support_weight = {});

// Numbers cells in the order their keys (CellKey::packed()) are first seen. Neighbouring
// pixels mostly share a cell, so a key equal to the previous one skips the lookup.
class CellNumbering {
 public:
  explicit CellNumbering(size_t expected_cells);
  int32_t numberOf(uint64_t packed_key) {
    if (packed_key != previous_key_) {
      const auto [number, fresh] =
          number_of_key_.insert(packed_key, static_cast<int32_t>(keys_.size()));
      if (fresh) keys_.push_back(packed_key);
      previous_key_ = packed_key;
      previous_number_ = number;
    }
    return previous_number_;
  }
  const std::vector<uint64_t>& keys() const { return keys_; }  // per number

 private:
  FlatIndex number_of_key_;
  std::vector<uint64_t> keys_;
  uint64_t previous_key_ = kNoCell;
  int32_t previous_number_ = -1;
};

// The first step of grouping points by cell, a counting sort: from each numbered cell's point
// count, puts the cells with points in `out` in key order with their offsets, sizes its point
// arrays (colors and weights when asked), and returns the slot of each number's first point.
// The caller then scatters the points, each cell's in their own order.
std::vector<uint32_t> layOutCells(const CellNumbering& numbering,
                                  std::span<const uint32_t> point_count, bool colored,
                                  bool weighted, CellDecomposition& out);

// CellKey::packed() of the point's cell, or kNoCell when it is not finite or out of range;
// `cells_per_m` is 1 / cell size, computed once for many points.
inline uint64_t packedCellOf(const Eigen::Vector3f& point_W, double cells_per_m) {
  return CellKey::packedOfScaled(point_W.cast<double>() * cells_per_m);
}

class LocalModelBuilder {
 public:
  explicit LocalModelBuilder(const MappingConfig& config);
  // Polygons of every cell with more than n_min points, in cell-key order. RMSAC samples
  // from `seed` alone (the keyframe's id), so a keyframe gives the same polygons whatever
  // came before it: a replay resumed after a restart builds the map an unbroken one builds.
  std::vector<LocalPolygon> build(const CellDecomposition& cells, uint32_t seed);

 private:
  MappingConfig config_;
};

}  // namespace flatland::mapping
