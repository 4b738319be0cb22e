# A street seen from a stereo pair on a car (the Karlsruhe recordings): what differs from
# config/default.yaml, whose values hold for every key not set here.
#   flatland-server --config config/street.yaml --source kitti:DIR
stereo:
  downsample: 2                   # match at half resolution: SGBM 4-5x faster, depth 2x coarser
  max_depth_m: 40.0               # far street points pin the odometry's rotation (docs/evaluation.md)

mapping:
  max_range_m: 12.0               # the street's surfaces lie beyond the default 3 m
  cell_size_m: 0.25               # stereo depth at 10 m is good to a few cm, not to 1 cm
  rmsac_inlier_m: 0.05
  merge_distance_m: 0.05
  point_stride: 4                 # every 4th row and column: a car makes every frame a keyframe
  densify_below_points: 0         # far cells stay sparse rather than doubling the mapper's time
  hybrid:
    point_cell_size_m: 0.05       # at most 6 point cells per axis of a map cell
