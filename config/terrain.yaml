# Airborne lidar terrain (the ISPRS filter-test samples, 0.2 to 1 point per m2): what differs
# from config/default.yaml, whose values hold for every key not set here.
#   flatland-eval ground --cloud samp12-utm.pcd --reference samp12-utm-ground.pcd
mapping:
  cell_size_m: 8.0                # 13 to 64 points a cell at these densities
  max_range_m: 2000.0             # the whole sample: W's origin is at its corner
  n_poly: 2                       # a cell with ground and a roof or a canopy keeps both
  rmsac_inlier_m: 0.15            # lidar height noise and the terrain's curvature within a cell
  merge_distance_m: 0.15
  hull_tolerance_m: 0.05
  labels:
    ground_seed_height_m: 8.0     # seeds: level polygons within a cell of the low ground (z = 0)
    ground_grow_distance_m: 1.0   # neighbouring 8 m patches of one slope differ by tens of cm
  hybrid:
    point_cell_size_m: 2.0        # at most 6 point cells per axis of a map cell

streaming:
  position_quantisation_m: 0.125  # the lattice codes a cell in at most 64 steps
