# A closed-riser stair flight of 8 rises (0.17 m rise, 0.30 m run): 7 treads, then a landing.
name: stairs
description: ground, a stair flight of 7 treads and 8 rises, a landing 1.36 m up
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 25}
trajectory:
  speed_m_s: 0.4
  waypoints: [[-1, 0, 0], [1.5, 0, 0], [2.8, 0, 0], [5.2, 0, 1.36], [6.5, 0, 1.36]]
surfaces:
  - {type: ground, min: [-4, -5], max: [12, 5]}
  - {type: stairs, origin: [3, 0, 0], yaw_deg: 0, rise_m: 0.17, run_m: 0.30, width_m: 1.4, count: 7, landing_riser: true}
  - {type: platform, min: [5.1, -2, 0], max: [8.5, 2, 1.36]}
  - {type: wall, from: [3, -0.8], to: [5.1, -0.8], height_m: 1.0, thickness_m: 0.1}
