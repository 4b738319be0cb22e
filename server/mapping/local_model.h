// The local model of one keyframe (JFR 2009 Algorithm 1): its registered points decomposed
// into grid cells of `cell_size_m` (the one global grid of W), up to `n_poly` planes per cell
// found with RMSAC, each turned into the convex hull of its projected inliers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "core/cell_key.h"
#include "core/convex_polygon.h"
#include "core/image.h"
#include "mapping/mapping_config.h"

namespace flatland::mapping {

struct LocalPolygon {
  CellKey cell;
  ConvexPolygon polygon;  // in W
  int64_t support = 0;    // inlier count
};

// The points of one keyframe grouped by cell, in flat arrays: points_W sorted by cell key,
// cell i owning points [offsets[i], offsets[i + 1]).
struct CellDecomposition {
  std::vector<CellKey> cells;
  std::vector<uint32_t> offsets;
  std::vector<Eigen::Vector3f> points_W;
  std::vector<Rgb8> colors;  // parallel to points_W, empty when the cloud has none
};

// Groups finite points into cells (non-finite ones are skipped).
CellDecomposition decompose(std::span<const Eigen::Vector3f> points_W, std::span<const Rgb8> colors,
                            double cell_size_m);

struct RmsacResult {
  bool found = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
  std::vector<uint32_t> inliers;  // indices into the points given
  // Standard deviation of the inliers along the plane's shorter in-plane axis: near zero for
  // a sliver (nearly collinear points), whose plane is undetermined about its axis.
  double minor_spread_m = 0;
};

// RMSAC (Chum and Matas 2002): MSAC scoring with the T(1,1) pre-test: a hypothesis is only
// scored on all points if one random point is an inlier. The winner is refined by least
// squares on its inliers.
RmsacResult fitPlaneRmsac(std::span<const Eigen::Vector3f> points, double inlier_m, int iterations,
                          bool pretest, std::mt19937& rng);

class LocalModelBuilder {
 public:
  explicit LocalModelBuilder(const MappingConfig& config, uint32_t seed = 1);
  // Polygons of every cell with more than n_min points, in cell-key order.
  std::vector<LocalPolygon> build(const CellDecomposition& cells);

 private:
  MappingConfig config_;
  std::mt19937 rng_;
};

}  // namespace flatland::mapping
