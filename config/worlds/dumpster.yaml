# A large box (a dumpster, 2.4 m x 1.6 m x 1.3 m) in the way: the path must go around it.
name: dumpster
description: ground with a dumpster-sized box to detour around, walls on both sides
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 25}
trajectory:
  speed_m_s: 0.5
  waypoints: [[0, 0, 0], [2, 1.6, 0], [4, 2.0, 0], [6, 1.6, 0], [8, 0, 0]]
surfaces:
  - {type: ground, min: [-4, -6], max: [14, 6]}
  - {type: box, min: [2.8, -0.8, 0], max: [5.2, 0.8, 1.3]}
  - {type: wall, from: [-2, 4], to: [12, 4], height_m: 2.0, thickness_m: 0.2}
  - {type: wall, from: [-2, -4], to: [12, -4], height_m: 2.0, thickness_m: 0.2}
