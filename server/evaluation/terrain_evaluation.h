// Ground label against a reference bare-earth classification of airborne lidar (the ISPRS
// WG III/3 filter test, Sithole and Vosselman 2004): the cloud is mapped as one keyframe, and
// each point counts as ground when the polygon of its cell nearest to it is labelled ground
// and within the inlier distance. Precision and recall of that call against the reference,
// and the test's type I (bare earth rejected), type II (objects accepted) and total errors.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/status.h"
#include "mapping/mapping_config.h"
#include "mapping/polygon_map.h"

namespace flatland::evaluation {

struct GroundPointEvaluation {
  size_t true_ground = 0;    // reference ground, labelled ground
  size_t false_ground = 0;   // reference object, labelled ground (type II)
  size_t missed_ground = 0;  // reference ground, not labelled ground (type I)
  size_t true_object = 0;    // reference object, not labelled ground

  size_t points() const { return true_ground + false_ground + missed_ground + true_object; }
  double precision() const { return ratio(true_ground, true_ground + false_ground); }
  double recall() const { return ratio(true_ground, true_ground + missed_ground); }
  double typeIError() const { return ratio(missed_ground, true_ground + missed_ground); }
  double typeIIError() const { return ratio(false_ground, false_ground + true_object); }
  double totalError() const { return ratio(false_ground + missed_ground, points()); }

 private:
  static double ratio(size_t a, size_t b) { return b > 0 ? static_cast<double>(a) / b : 0; }
};

// `is_ground[i]` is the reference class of `points_W[i]`.
GroundPointEvaluation evaluateGroundPoints(const mapping::PolygonMap& map,
                                           std::span<const Eigen::Vector3f> points_W,
                                           const std::vector<bool>& is_ground,
                                           double max_distance_m);

struct TerrainEvaluation {
  GroundPointEvaluation points;
  size_t reference_ground_points = 0;
  size_t polygons = 0, ground_polygons = 0;
  // Where W's origin lies in the cloud's frame (e.g. UTM): the cloud's smallest x and y, and
  // the first percentile of its heights, where the ground wave starts.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double map_ms = 0;  // the one keyframe's local model, merge, refinement and labels
};

// Maps `cloud_pcd` with `config` and scores its ground label against `reference_pcd`, the
// cloud's points that are bare earth (matched by their exact coordinates). Errors: a file
// that cannot be read, an empty cloud, reference points that are not in the cloud.
StatusOr<TerrainEvaluation> evaluateTerrain(const std::string& cloud_pcd,
                                            const std::string& reference_pcd,
                                            const mapping::MappingConfig& config);

}  // namespace flatland::evaluation
