# A closed square path around a 4 m block inside a walled yard: the camera returns to where
# it started, for loop closure.
name: loop
description: a closed 32 m path around a central block, walls around the yard
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5, rate_hz: 30,
         baseline_m: 0.12, mount_height_m: 0.6, mount_x_m: 0.1, mount_pitch_deg: 20}
trajectory:
  speed_m_s: 1.0
  closed: true
  waypoints: [[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]]
surfaces:
  - {type: ground, min: [-8, -8], max: [8, 8]}
  - {type: box, min: [-2, -2, 0], max: [2, 2, 1.5]}
  - {type: wall, from: [-7, -7], to: [7, -7], height_m: 2.0, thickness_m: 0.2}
  - {type: wall, from: [7, -7], to: [7, 7], height_m: 2.0, thickness_m: 0.2}
  - {type: wall, from: [7, 7], to: [-7, 7], height_m: 2.0, thickness_m: 0.2}
  - {type: wall, from: [-7, 7], to: [-7, -7], height_m: 2.0, thickness_m: 0.2}
  - {type: box, min: [5, -1, 0], max: [6, 1, 0.8]}
  - {type: box, min: [-1, 5, 0], max: [1, 6, 0.5]}
