# A partial configuration: every key not given keeps its default.
source:
  uri: synthetic:two_level
  max_frames: 100
odometry:
  pose_source: ground_truth
mapping:
  cell_size_m: 0.2
service:
  port: 0
  allowed_origins: [http://localhost:5173]
loop_closure:
  enabled: false
