#include "mapping/mapping_config.h"

#include "core/config.h"

namespace flatland::mapping {

using namespace config;  // NOLINT: the require* checks

Status LabelConfig::validate() const {
  if (vertical_min_angle_deg <= level_max_angle_deg) {
    return fieldError("vertical_min_angle_deg", "must be greater than level_max_angle_deg");
  }
  if (stairs_max_rise_m <= stairs_min_rise_m) {
    return fieldError("stairs_max_rise_m", "must be greater than stairs_min_rise_m");
  }
  if (ramp_max_angle_deg <= ramp_min_angle_deg) {
    return fieldError("ramp_max_angle_deg", "must be greater than ramp_min_angle_deg");
  }
  return firstError({requireInRange("level_max_angle_deg", level_max_angle_deg, 0, 90),
                     requireInRange("vertical_min_angle_deg", vertical_min_angle_deg, 0, 90),
                     requireNonNegative("ground_seed_height_m", ground_seed_height_m),
                     requireInRange("ground_grow_angle_deg", ground_grow_angle_deg, 0, 90),
                     requireNonNegative("ground_grow_distance_m", ground_grow_distance_m),
                     requirePositive("stairs_search_radius_m", stairs_search_radius_m),
                     requireInRange("stairs_min_steps", stairs_min_steps, 2, 1000),
                     requirePositive("stairs_min_rise_m", stairs_min_rise_m),
                     requirePositive("stairs_max_tread_depth_m", stairs_max_tread_depth_m),
                     requireInRange("stairs_max_tread_tilt_deg", stairs_max_tread_tilt_deg, 0, 90),
                     requireNonNegative("stairs_min_tread_area_m2", stairs_min_tread_area_m2),
                     requireInRange("ramp_min_angle_deg", ramp_min_angle_deg, 0, 90),
                     requireInRange("ramp_max_angle_deg", ramp_max_angle_deg, 0, 90)});
}

Status HybridConfig::validate() const {
  for (const auto& label : polygon_labels) {
    RETURN_IF_ERROR(requireOneOf("polygon_labels", label,
                                 {"ground", "level", "vertical", "stairs", "unknown", "ramp"}));
  }
  return firstError({requirePositive("point_cell_size_m", point_cell_size_m),
                     requirePositive("max_points_per_cell", max_points_per_cell)});
}

Status MappingConfig::validate() const {
  // A cell cannot be both sparse and dense.
  if (thin_above_points > 0 && thin_above_points <= densify_below_points) {
    return invalidArgument("thin_above_points (" + std::to_string(thin_above_points) +
                           ") must be 0 or above densify_below_points (" +
                           std::to_string(densify_below_points) + ")");
  }
  // A point cell's index in its map cell is one byte.
  if (cell_size_m / hybrid.point_cell_size_m > kMaxPointCellsPerAxis + 1e-9) {
    return fieldError(
        "hybrid.point_cell_size_m",
        "must be at least cell_size_m / " + std::to_string(kMaxPointCellsPerAxis) + " (" +
            std::to_string(cell_size_m / kMaxPointCellsPerAxis) + "): a cell holds at most " +
            std::to_string(kMaxPointCellsPerAxis * kMaxPointCellsPerAxis * kMaxPointCellsPerAxis) +
            " point cells");
  }
  return firstError(
      {requirePositive("cell_size_m", cell_size_m), requirePositive("max_range_m", max_range_m),
       requireInRange("point_stride", point_stride, 1, 16),
       requireNonNegative("densify_below_points", densify_below_points),
       requireNonNegative("thin_above_points", thin_above_points),
       requireInRange("n_min", n_min, 3, 1e6), requireInRange("n_poly", n_poly, 1, 16),
       requirePositive("rmsac_iterations", rmsac_iterations),
       requirePositive("rmsac_inlier_m", rmsac_inlier_m),
       requireNonNegative("min_polygon_width_m", min_polygon_width_m),
       requireNonNegative("hull_tolerance_m", hull_tolerance_m),
       requireInRange("merge_angle_deg", merge_angle_deg, 0, 90),
       requireNonNegative("merge_distance_m", merge_distance_m)});
}

}  // namespace flatland::mapping
