# Two floors joined by a stair flight (5 treads, 6 rises) and an 18 degree ramp, with a low overhang on
# the ground floor: the multi-region planning world of JFR 2009 section 6.
name: two_level
description: ground floor and an upper floor 1.02 m up, a stair flight, a ramp, an overhang
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 25}
trajectory:
  speed_m_s: 0.4
  waypoints: [[-1, -1, 0], [1.5, -1.2, 0], [3.6, -1, 0], [4.2, -1, 0], [6.0, -1, 1.02],
              [7.5, -0.6, 1.02], [8.2, 0.8, 1.02]]
surfaces:
  - {type: ground, min: [-4, -6], max: [14, 6]}
  - {type: platform, min: [5.7, -3, 0], max: [10, 3.5, 1.02], top_label: level}
  - {type: stairs, origin: [4.2, -1, 0], yaw_deg: 0, rise_m: 0.17, run_m: 0.30, width_m: 1.2, count: 5, landing_riser: true}
  - {type: ramp, from: [2.5, 2.2, 0], to: [5.7, 2.2, 1.02], width_m: 1.2, thickness_m: 0.1}
  - {type: overhang, min: [0.5, -4.5, 0.35], max: [2.5, -2.5, 0.45]}
  - {type: box, min: [0.6, -4.4, 0], max: [0.7, -4.3, 0.35]}
  - {type: wall, from: [-3, 5], to: [13, 5], height_m: 2.5, thickness_m: 0.2}
