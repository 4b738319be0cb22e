// Map quality against a synthetic world's ground truth: every polygon is matched to the box
// face it lies on; label accuracy is area-weighted per true label, plane error is the RMS
// distance of polygon vertices to the true face.
#pragma once

#include <array>
#include <vector>

#include "core/label.h"
#include "mapping/polygon_map.h"
#include "sensors/synthetic_world.h"

namespace flatland::evaluation {

struct Mislabel {
  uint64_t polygon_id;
  Eigen::Vector3d centroid_W, normal_W;
  Label truth, predicted;
  double area_m2;
};

struct LabelEvaluation {
  std::vector<Mislabel> mislabels;
  std::array<double, kLabelCount> true_area_m2{};     // by true label
  std::array<double, kLabelCount> correct_area_m2{};  // ... labelled correctly
  // confusion_m2[true][predicted]: area per pair of labels.
  std::array<std::array<double, kLabelCount>, kLabelCount> confusion_m2{};
  double stair_tread_area_m2 = 0, stair_tread_correct_m2 = 0;
  double unmatched_area_m2 = 0;  // polygons on no true face (ghosts)
  double plane_rms_m = 0;        // over matched polygons' vertices
  size_t polygons = 0;

  double accuracy(Label label) const {
    const double total = true_area_m2[static_cast<int>(label)];
    return total > 0 ? correct_area_m2[static_cast<int>(label)] / total : 0;
  }
  double stairTreadRecall() const {
    return stair_tread_area_m2 > 0 ? stair_tread_correct_m2 / stair_tread_area_m2 : 0;
  }
};

// `max_distance_m`: how far from a face (and beyond its edges) a polygon centroid may be.
LabelEvaluation evaluateLabels(const std::vector<mapping::MapPolygon>& polygons,
                               const sensors::SyntheticWorld& world, double max_distance_m);

// The duplicate-surface measure of loop closure: pairs of polygons in the same or neighbouring
// cells that are parallel (within `max_angle_rad`), face the same way, overlap in projection
// (either centroid projects inside the other) and lie between `min_offset_m` and
// `max_offset_m` apart along the normal -- one surface mapped twice by drifted poses.
size_t countDuplicateSurfaces(const mapping::PolygonMap& map, double min_offset_m,
                              double max_offset_m, double max_angle_rad);

}  // namespace flatland::evaluation
