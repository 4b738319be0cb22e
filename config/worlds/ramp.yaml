# A 18 degree ramp (1.0 m over 3.0 m) up to a platform: sloped terrain that is neither level
# nor vertical.
name: ramp
description: ground, an 18.4 degree ramp and a platform 1.0 m up
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 25}
trajectory:
  speed_m_s: 0.4
  waypoints: [[-1, 0, 0], [1.5, 0, 0], [3, 0, 0], [6, 0, 1.0], [7.5, 0, 1.0]]
surfaces:
  - {type: ground, min: [-4, -5], max: [12, 5]}
  - {type: ramp, from: [3, 0, 0], to: [6, 0, 1.0], width_m: 1.6, thickness_m: 0.1}
  - {type: platform, min: [6, -2, 0], max: [9, 2, 1.0]}
