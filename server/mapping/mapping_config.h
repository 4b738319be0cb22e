// Configuration of the polygonal semantic map (JFR 2009 section 5).
#pragma once

#include <string>
#include <vector>

#include "core/status.h"

namespace flatland::mapping {

struct LabelConfig {
  double level_max_angle_deg = 15.0;     // section 5.4: level = under 15 deg to horizontal
  double vertical_min_angle_deg = 75.0;  // section 5.4: vertical = over 75 deg
  double ground_seed_height_m = 0.02;    // section 5.4: seeds within 2 cm of z = 0
  double ground_grow_angle_deg = 15.0;   // section 5.4: wave to neighbours within 15 deg
  double ground_grow_distance_m = 0.02;  // section 5.4: ... and 2 cm
  double stairs_search_radius_m = 0.2;   // Algorithm 2
  int stairs_min_steps = 2;
  double stairs_min_rise_m = 0.1;  // height between consecutive treads
  double stairs_max_rise_m = 0.3;
  double stairs_max_tread_depth_m = 0.6;    // wider level regions are floors and landings
  double stairs_max_tread_tilt_deg = 10.0;  // treads are level, not noisy patches of a slope
  double stairs_min_tread_area_m2 = 0.04;   // smaller level patches are noise
  bool ramp_enabled = false;
  double ramp_min_angle_deg = 5.0;
  double ramp_max_angle_deg = 30.0;

  template <typename F>
  void fields(F& f) {
    f("level_max_angle_deg", level_max_angle_deg);
    f("vertical_min_angle_deg", vertical_min_angle_deg);
    f("ground_seed_height_m", ground_seed_height_m);
    f("ground_grow_angle_deg", ground_grow_angle_deg);
    f("ground_grow_distance_m", ground_grow_distance_m);
    f("stairs_search_radius_m", stairs_search_radius_m);
    f("stairs_min_steps", stairs_min_steps);
    f("stairs_min_rise_m", stairs_min_rise_m);
    f("stairs_max_rise_m", stairs_max_rise_m);
    f("stairs_max_tread_depth_m", stairs_max_tread_depth_m);
    f("stairs_max_tread_tilt_deg", stairs_max_tread_tilt_deg);
    f("stairs_min_tread_area_m2", stairs_min_tread_area_m2);
    f("ramp_enabled", ramp_enabled);
    f("ramp_min_angle_deg", ramp_min_angle_deg);
    f("ramp_max_angle_deg", ramp_max_angle_deg);
  }
  Status validate() const;
};

// Point cells along each axis of a map cell at most (6^3 fit the one-byte index of a surfel).
constexpr int kMaxPointCellsPerAxis = 6;

struct HybridConfig {
  std::vector<std::string> polygon_labels = {"ground", "level"};  // section 5.5
  double point_cell_size_m = 0.02;  // surfel cell for accumulated points (Henry et al.)
  int max_points_per_cell = 64;

  template <typename F>
  void fields(F& f) {
    f("polygon_labels", polygon_labels);
    f("point_cell_size_m", point_cell_size_m);
    f("max_points_per_cell", max_points_per_cell);
  }
  Status validate() const;
};

struct MappingConfig {
  double cell_size_m = 0.1;           // grid-aligned octree leaf (section 5.1)
  double max_range_m = 3.0;           // farther points are too noisy to map
  int point_stride = 2;               // organized clouds: every n-th row and column
  int densify_below_points = 64;      // ... and every point of cells with fewer, 0: never
  int thin_above_points = 0;          // ... a cell with more: every 2nd grid row, column; 0: never
  int n_min = 5;                      // Algorithm 1: minimum points per cell
  int n_poly = 1;                     // Algorithm 1: planes per cell
  int rmsac_iterations = 50;          // Algorithm 1
  double rmsac_inlier_m = 0.02;       // Algorithm 1: inlier distance
  bool rmsac_pretest = true;          // T(d,d) pre-test (Chum and Matas 2002)
  double min_polygon_width_m = 0.01;  // inlier spread across a polygon's short axis
  double hull_tolerance_m = 0.005;    // inlier hulls traced to this, then vertices this close
                                      // to a chord dropped
  double merge_angle_deg = 15.0;      // section 5.3
  double merge_distance_m = 0.02;     // section 5.3
  bool refine_remove_lone = true;     // section 5.3
  bool refine_remove_duplicates = true;  // section 5.3
  bool refine_super_polygons = true;     // section 5.3: 2x2x2 groups
  LabelConfig labels;
  HybridConfig hybrid;

  template <typename F>
  void fields(F& f) {
    f("cell_size_m", cell_size_m);
    f("max_range_m", max_range_m);
    f("point_stride", point_stride);
    f("densify_below_points", densify_below_points);
    f("thin_above_points", thin_above_points);
    f("n_min", n_min);
    f("n_poly", n_poly);
    f("rmsac_iterations", rmsac_iterations);
    f("rmsac_inlier_m", rmsac_inlier_m);
    f("rmsac_pretest", rmsac_pretest);
    f("min_polygon_width_m", min_polygon_width_m);
    f("hull_tolerance_m", hull_tolerance_m);
    f("merge_angle_deg", merge_angle_deg);
    f("merge_distance_m", merge_distance_m);
    f("refine_remove_lone", refine_remove_lone);
    f("refine_remove_duplicates", refine_remove_duplicates);
    f("refine_super_polygons", refine_super_polygons);
    f("labels", labels);
    f("hybrid", hybrid);
  }
  Status validate() const;
};

}  // namespace flatland::mapping
