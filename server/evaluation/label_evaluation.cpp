#include "evaluation/label_evaluation.h"

#include <cmath>
#include <limits>

namespace flatland::evaluation {

LabelEvaluation evaluateLabels(const std::vector<mapping::MapPolygon>& polygons,
                               const sensors::SyntheticWorld& world, double max_distance_m) {
  LabelEvaluation e;
  double squared = 0;
  size_t vertices = 0;
  for (const mapping::MapPolygon& p : polygons) {
    ++e.polygons;
    const double area = p.polygon.area();
    const Eigen::Vector3d c = p.polygon.centroid();
    const Eigen::Vector3d n = p.polygon.plane().normal();
    // The nearest face that faces the same way and contains the centroid (within margin).
    const sensors::WorldBox* best_box = nullptr;
    int best_face = -1;
    double best_distance = max_distance_m;
    for (const auto& box : world.boxes()) {
      const Eigen::Vector3d local = box.R_W_B.transpose() * (c - box.center_W);
      for (int face = 0; face < 6; ++face) {
        const int axis = face / 2;
        const double sign = face % 2 == 0 ? -1 : 1;
        const Eigen::Vector3d face_normal = sign * box.R_W_B.col(axis);
        if (face_normal.dot(n) < std::cos(M_PI / 4)) continue;
        const double distance = std::abs(local[axis] - sign * box.half_extent_m[axis]);
        bool inside = true;
        for (int k = 0; k < 3; ++k) {
          if (k != axis && std::abs(local[k]) > box.half_extent_m[k] + max_distance_m)
            inside = false;
        }
        if (inside && distance < best_distance) {
          best_distance = distance;
          best_box = &box;
          best_face = face;
        }
      }
    }
    if (!best_box) {
      e.unmatched_area_m2 += area;
      continue;
    }
    const Label truth = best_box->face_labels[best_face];
    e.true_area_m2[static_cast<int>(truth)] += area;
    if (p.label == truth) {
      e.correct_area_m2[static_cast<int>(truth)] += area;
    } else {
      e.mislabels.push_back({p.id, c, n, truth, p.label, area});
    }
    e.confusion_m2[static_cast<int>(truth)][static_cast<int>(p.label)] += area;
    if (truth == Label::kStairs && best_face == 5) {
      e.stair_tread_area_m2 += area;
      if (p.label == Label::kStairs) e.stair_tread_correct_m2 += area;
    }
    const int axis = best_face / 2;
    const double sign = best_face % 2 == 0 ? -1 : 1;
    for (const auto& v : p.polygon.vertices3d()) {
      const Eigen::Vector3d local = best_box->R_W_B.transpose() * (v - best_box->center_W);
      const double d = local[axis] - sign * best_box->half_extent_m[axis];
      squared += d * d;
      ++vertices;
    }
  }
  e.plane_rms_m = vertices > 0 ? std::sqrt(squared / vertices) : 0;
  return e;
}

size_t countDuplicateSurfaces(const mapping::PolygonMap& map, double min_offset_m,
                              double max_offset_m, double max_angle_rad) {
  size_t pairs = 0;
  auto duplicates = [&](const mapping::MapPolygon& a, const mapping::MapPolygon& b) {
    if (a.polygon.plane().normal().dot(b.polygon.plane().normal()) <= 0) return false;
    if (a.polygon.plane().angleTo(b.polygon.plane()) > max_angle_rad) return false;
    const double offset = std::abs(a.polygon.distanceToPlane(b.polygon.centroid()));
    return offset >= min_offset_m && offset <= max_offset_m &&
           (a.polygon.containsProjection(b.polygon.centroid()) ||
            b.polygon.containsProjection(a.polygon.centroid()));
  };
  for (const auto& [key, cell] : map.cells()) {
    std::vector<const mapping::MapCell*> around{&cell};
    for (const CellKey& n : allNeighbours(key)) {
      if (const mapping::MapCell* other = map.cell(n)) around.push_back(other);
    }
    for (const mapping::MapPolygon& a : cell.polygons) {
      for (const mapping::MapCell* other : around) {
        for (const mapping::MapPolygon& b : other->polygons) {
          if (a.id < b.id && duplicates(a, b)) ++pairs;  // each pair once
        }
      }
    }
  }
  return pairs;
}

}  // namespace flatland::evaluation
