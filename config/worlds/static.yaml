# One view for 3000 frames (100 s at 30 Hz): with the keyframe gate at 0 every frame is a
# keyframe, so the map's memory shows whether it grows with the number of frames or only
# with the surface seen (./flatland bench, memory replay).
name: static
camera: {mount_pitch_deg: 30}
trajectory: {waypoints: [[0, 0, 0]], static_frames: 3000, static_yaw_deg: 0}
surfaces:
  - {type: ground, min: [-5, -5], max: [5, 5]}
  - {type: box, min: [1.5, -0.5, 0], max: [2.1, 0.5, 0.5]}
  - {type: box, min: [2.5, 0.8, 0], max: [3.0, 1.4, 1.0]}
  - {type: wall, from: [4, -3], to: [4, 3], height_m: 2, thickness_m: 0.2}
