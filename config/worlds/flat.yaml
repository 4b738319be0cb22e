# A flat textured floor with a far wall: the simplest world (5 m goals, flat-ground planning).
name: flat
description: flat ground, 20 m x 12 m, one wall at the far end
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 25}
trajectory:
  speed_m_s: 0.5
  waypoints: [[0, 0, 0], [2.5, 0.3, 0], [5, 0, 0], [7, 0, 0]]
surfaces:
  - {type: ground, min: [-4, -6], max: [16, 6]}
  - {type: wall, from: [9, -6], to: [9, 6], height_m: 2.5, thickness_m: 0.2}
