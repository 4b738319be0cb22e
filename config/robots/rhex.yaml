# RHex-like hexapod (JFR 2009 section 6): the robot the multi-gait planner was built for.
# Lengths in metres, speeds in m/s, turn rates in rad/s, costs per metre travelled (execution
# cost units).
name: rhex
length_m: 0.55             # footprint along the heading
width_m: 0.40              # footprint across
footprint_margin_m: 0.05   # kept clear around the footprint when planning (pose, map errors)
height_m: 0.30             # clearance it needs: no path under a lower ceiling
max_step_m: 0.08           # height change between neighbouring cells it walks over
max_stair_rise_m: 0.22     # largest rise its stair-climbing gait takes
turning_radius_m: 0.3      # of its car-like (Reeds-Shepp) paths on flat ground
max_slope_deg: 25          # steepest plane it walks on
gaits:
  - {name: fast_walk, speed_m_s: 0.5, turn_rate_rad_s: 1.0, cost_per_m: 1.0, turn_cost_per_rad: 0.2,
     labels: [ground, level]}
  - {name: slow_walk, speed_m_s: 0.2, turn_rate_rad_s: 0.8, cost_per_m: 2.5, turn_cost_per_rad: 0.2,
     labels: [ground, level, ramp, unknown]}
  - {name: turn_in_place, speed_m_s: 0.0, turn_rate_rad_s: 1.2, cost_per_m: 0.0, turn_cost_per_rad: 0.3,
     labels: [ground, level, ramp, unknown, stairs]}
  - {name: stair_climb, speed_m_s: 0.15, turn_rate_rad_s: 0.4, cost_per_m: 4.0, turn_cost_per_rad: 2.0,
     labels: [stairs, ground, level]}
  - {name: obstacle_climb, speed_m_s: 0.1, turn_rate_rad_s: 0.5, cost_per_m: 6.0, turn_cost_per_rad: 0.5,
     labels: [ground, level, ramp, unknown, stairs]}
