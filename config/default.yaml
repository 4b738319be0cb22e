# Flatland default configuration. Every key maps onto a typed config struct; unknown keys
# and bad values are errors naming this file and the line. Override any value with
#   flatland-server --config FILE --set section.key=value
# Sources: "JFR 2009" = Rusu et al., Leaving Flatland, J. Field Robotics 26(10), 2009;
# "IROS 2008" = the conference version; "Henry 2010" = Henry et al., RGB-D Mapping, ISER 2010.
# "Flatland" marks our own default where the papers give no number.

logging:
  level: info                     # trace | debug | info | warn | error | off

threads:                          # inside the libraries (Flatland): the pipeline's threads use the cores
  opencv: 1                       # threads per OpenCV call (SGBM, optical flow, ORB); 0 = one per core

source:
  uri: "synthetic:two_level"      # KIND:PATH: synthetic, 7scenes, tum, kitti, euroc, middlebury, pcd, gst
  max_frames: 0                   # 0 = every frame
  first_frame: 0                  # start at this frame of the recording (max_frames count from it)
  realtime: true                  # replay at the recorded rate (--headless: as fast as possible)
  playback_speed: 1.0             # realtime: the recorded rate times this (1.5: 10 Hz at 15 Hz)
  worlds_dir: config/worlds       # where synthetic:NAME finds NAME.yaml
  stereo_calibration: ""          # gst: the stereo camera's file (flatland-calibrate stereo)
  thread_nice: 5                  # the reader's nice value: reading has slack, keyframes' odometry
                                  # and map update are latency (7-Scenes at 30 Hz: p99 -4 to -7 ms) (Flatland)

synthetic_noise:                  # sensor models of the synthetic renderer (Flatland)
  seed: 42
  depth_model: stereo             # none | stereo | kinect: which noise the depth image gets
  max_depth_m: 10.0               # farther depth pixels are invalid
  image_noise_sigma: 2.0          # grey-level noise of the rendered images
  stereo_disparity_sigma_px: 0.25 # disparity noise: depth error grows with range^2
  kinect_sigma_coefficient: 1.425e-3  # sigma_z = c z^2 m (Khoshelham & Elberink 2012)
  hole_fraction: 0.01             # pixels without depth
  gyro_noise_rad_s: 1.7e-4        # white noise per sample (EuRoC ADIS16448 class)
  gyro_bias_rad_s: 2.0e-3         # constant bias per run
  accel_noise_m_s2: 2.0e-3
  accel_bias_m_s2: 3.0e-2
  imu_rate_hz: 200
  render_right_image: false       # also render the stereo pair's right image (a second render):
                                  # stereo matching reads it, the rendered depth does not need it

stereo:                           # OpenCV StereoSGBM / StereoBM (JFR 2009 section 4 uses dense stereo)
  algorithm: sgbm_3way            # sgbm | sgbm_3way | hh | bm
  min_disparity: 0
  num_disparities: 128            # multiple of 16
  block_size: 5                   # odd
  p1: 0                           # 0: 8 * block_size^2 (OpenCV's recommendation)
  p2: 0                           # 0: 32 * block_size^2
  disp12_max_diff: 1              # left-right consistency (px)
  pre_filter_cap: 63
  uniqueness_ratio: 10            # percent
  speckle_window_size: 100        # speckle filter region (px)
  speckle_range: 2                # disparity variation inside a speckle region
  max_depth_m: 30.0               # farther points are dropped
  fill_holes: true                # invalid pixels take the farther valid neighbour on their row
  downsample: 1                   # match at 1/N resolution (1, 2, 4): ~N^3 less work, N x coarser depth
  coarse_range: true              # search only the disparities a 1/4-resolution match finds,
  coarse_range_bands: 4           # ... in each of this many bands of rows
  coarse_range_margin_px: 8       # ... widened by this much (full-size pixels)
  coarse_range_outlier_fraction: 0.005  # ... but for isolated clusters of its matches this small

odometry:
  pose_source: visual             # visual | ground_truth (judge the map without odometry error)
  detector: fast                  # fast | orb | gftt; JFR 2009 section 4 tracks FAST-like corners
  max_features: 1000              # Flatland
  fast_threshold: 20              # Flatland
  klt_window_px: 21               # Flatland (15 tracks 7-Scenes better, loses Karlsruhe)
  klt_pyramid_levels: 3           # Flatland
  ransac_iterations: 200          # three-point hypotheses (JFR 2009 section 4; count: Flatland)
  ransac_inlier_px: 1.0           # reprojection inlier threshold (Flatland; measured)
  min_inliers: 15                 # below this VO has failed and the IMU fills in (Flatland)
  refine_nonlinear: true          # least squares on reprojection error (JFR 2009 section 4)
  keyframe_min_inlier_fraction: 1 # track a keyframe while this share of its features are inliers; 1: in practice frame to frame
                                  # (0.85: 7-Scenes ATE 0.7x, chosen on its first half; worse on two_level)
  keyframe_translation_m: 0.1     # keyframe gate (JFR 2009 section 4)
  keyframe_rotation_rad: 0.1      # keyframe gate (JFR 2009 section 4); both 0: every frame
  imu_fill_in: true               # rotation from the IMU when VO fails (JFR 2009 section 4)
  imu_tilt_time_constant_s: 1     # roll and pitch held to the accelerometer's gravity; 0: off
                                  # (Flatland; chosen on two_level, reported on stairs)
  imu_tilt_window_s: 2            # the accelerometer integrated over this window against the VO's velocity
  icp_alpha: 0.5                  # RGBD-ICP feature weight: 0 = ICP only, 1 = RANSAC only (Henry 2010;
                                  # 7-Scenes dev ATE 0.048 m vs 0.056 RANSAC only, 0.22 ICP only)
  icp_iterations: 5               # Flatland: converged on 7-Scenes dev (3 is worse, 10 no better)
  icp_downsample_m: 0.02          # ICP on downsampled clouds (Henry 2010; size: Flatland)
  icp_max_correspondence_m: 0.05  # reject pairs farther apart (Henry 2010; value: Flatland)
  icp_outlier_fraction: 0.1       # reject the worst percentage of pairs (Henry 2010; value: Flatland)
  icp_reject_boundary: true       # reject pairs on depth boundaries (Henry 2010)

loop_closure:                     # Henry 2010 section III-C; Leaving Flatland lists it as future work
  enabled: true
  candidate_radius_m: 2.0         # keyframes with a similar estimated pose (Flatland)
  min_keyframe_gap: 30            # skip the most recent keyframes (Flatland)
  max_candidates: 3               # verified per keyframe, by pose then appearance (Flatland)
  vocabulary_words: 256           # ORB bag of words for place recognition (Flatland)
  min_inliers: 40                 # RANSAC verification (Henry 2010; value: Flatland)
  max_inlier_rms_m: 0.03          # RGBD-ICP verification, distances scaled to 1 m (Flatland)
  loop_sigma_m: 0.02              # std dev of a loop constraint, m and rad (Flatland)
  odometry_drift_fraction: 0.02   # std dev of odometry per metre travelled (Flatland)
  huber_scale: 1.0                # robust loss of the pose graph, in std devs (Flatland)
  thread_nice: 10                 # its thread's nice value: under load the mapper comes first

mapping:                          # JFR 2009 section 5, IROS 2008 section 3
  cell_size_m: 0.1                # grid-aligned octree leaf (JFR 2009 section 5.1; size: Flatland)
  max_range_m: 3.0                # farther stereo points are too noisy (3.6 cm at 3 m; Flatland)
  point_stride: 2                 # organized clouds: every 2nd row and column (Flatland)
  densify_below_points: 64        # ... and every pixel of cells with fewer on that grid: far or
                                  # oblique stereo surfaces need them (RGB-D depth is under half
                                  # as noisy at 3 m; 0 turns it off) (Flatland)
  thin_above_points: 0            # ... and every other grid row and column of cells with more:
                                  # near RGB-D surfaces are oversampled (0: off; ./flatland bench
                                  # replays 7-Scenes with 128) (Flatland)
  n_min: 5                        # Algorithm 1: minimum points in a cell
  n_poly: 1                       # Algorithm 1: planes per cell
  rmsac_iterations: 50            # Algorithm 1 RMSAC (count: Flatland)
  rmsac_inlier_m: 0.02            # Algorithm 1 inlier distance (value: Flatland)
  rmsac_pretest: true             # T(d,d) pre-test, Chum and Matas 2002 (JFR 2009 section 5.2)
  min_polygon_width_m: 0.01       # slivers (nearly collinear inliers) give no polygon (Flatland)
  hull_tolerance_m: 0.005         # a cell's inlier hull is traced to this (strips: Bentley, Faust and
                                  # Preparata 1982), then its vertices within this of their
                                  # neighbours' chord are dropped (Flatland)
  merge_angle_deg: 15.0           # similar polygons: normals within 15 deg (JFR 2009 section 5.3)
  merge_distance_m: 0.02          # ... and polygon distance under 2 cm (JFR 2009 section 5.3)
  refine_remove_lone: true        # refinement: drop polygons without neighbours (JFR 2009 section 5.3)
  refine_remove_duplicates: true  # refinement: drop the smaller of close duplicates (section 5.3)
  refine_super_polygons: true     # refinement: 2x2x2 similar groups -> one polygon (section 5.3)
  labels:                         # JFR 2009 section 5.4
    level_max_angle_deg: 15.0     # level: normal within 15 deg of vertical
    vertical_min_angle_deg: 75.0  # vertical: normal over 75 deg from vertical
    ground_seed_height_m: 0.02    # ground seeds: level polygons within 2 cm of z = 0
    ground_grow_angle_deg: 15.0   # ground wave: neighbours within 15 deg ...
    ground_grow_distance_m: 0.02  # ... and 2 cm of a ground polygon
    stairs_search_radius_m: 0.2   # Algorithm 2: vertical neighbours of horizontal centroids
    stairs_min_steps: 2           # Flatland
    stairs_min_rise_m: 0.1        # treads of one flight differ in height by 10 ... (Flatland; at 5 cm
                                  # far floor patches lifted by noise counted as steps)
    stairs_max_rise_m: 0.3        # ... 30 cm (Flatland)
    stairs_max_tread_depth_m: 0.6 # wider level regions are floors or landings (Flatland)
    stairs_max_tread_tilt_deg: 10.0 # treads are level, not noisy patches of a slope (Flatland)
    stairs_min_tread_area_m2: 0.04  # smaller level patches are noise (Flatland)
    ramp_enabled: false           # optional label (Flatland)
    ramp_min_angle_deg: 5.0
    ramp_max_angle_deg: 30.0
  hybrid:                         # JFR 2009 section 5.5
    polygon_labels: [ground, level]  # sent as polygons; everything else as sampled points
    point_cell_size_m: 0.02       # surfel-style accumulation cell (Henry 2010 surfels; size: Flatland)
    max_points_per_cell: 64       # sampled points kept per map cell (Flatland)

planning:                         # JFR 2009 sections 6 and 7
  robot_profile: config/robots/rhex.yaml
  grid_resolution_m: 0.05         # decomposition raster (JFR 2009 section 6.2; value: Flatland)
  astar_theta_bins: 16            # A* heading lattice (JFR 2009 section 6.3; value: Flatland)
  astar_max_expansions: 200000    # A* budget at aggressiveness 1, a quarter at 0 (section 7)
  line_horizon_m: 3.0             # joystick: virtual goal on the farthest ground this far along the line (section 7)
  max_goal_outside_map_m: 5.0     # a point goal farther outside the mapped terrain is refused (Flatland)
  # Weights of the seven execution-cost features of JFR 2009 section 6.3: roll/tilt of the
  # plane under the robot, mean squared deviation, max deviation, normal pitch/roll, normal
  # spread, projected-area ratio (missing data), gait constant.
  cost_weights: [1.0, 4.0, 2.0, 1.0, 1.0, 2.0, 1.0]
  sbl_range_m: 0.5                # OMPL SBL on flat ground (JFR 2009 section 6.3; value: Flatland)
  flat_ground_curves: reeds_shepp # car-like paths on flat ground: reeds_shepp | dubins (section 6.3)
  flat_ground_direct_first: true # check the one curve from start to goal before running SBL
  ompl_seed: 7                    # OMPL random seed, set once per process (reproducible plans)
  max_planning_time_ms: 200       # Flatland
  transition_samples: 10          # transitions per region pair (section 6.4; 10 beat 5 and 20 on two_level)
  planning_time_weight: 0.01      # edge costs: planning time (ms) against execution (section 6.4)
  rls_forgetting: 0.98            # recursive least squares of a_p d + b_p (section 6.4)
  default_aggressiveness: 0.5     # section 7
  line_following_weight: 5.0      # joystick-direction penalty per metre off the line (section 7)
  carrot_lookahead_m: 1.0         # the robot link's carrot: plan waypoints this far ahead of the robot
  held_replan_remaining_m: 1.5    # a held joystick's plan is kept until less than this (or half of a shorter plan) is left

streaming:                        # hybrid model over the wire (JFR 2009 section 5.5)
  position_quantisation_m: 0.01   # vertex lattice of the geometry chunks
  polygon_codec: lattice          # lattice (about 4x smaller) or draco (a mesh per chunk)
  point_codec: lattice            # lattice (smaller, faster) or draco (a point cloud per chunk)
  draco_compression_level: 7      # 0 fast .. 10 small
  chunk_block_cells: 8            # a geometry chunk covers 8 x 8 x 8 cells (1 to 8)
  default_budget_bytes_per_s: 0   # 0 = unlimited until the client subscribes with a budget
  max_budget_bytes_per_s: 0       # 0 = no server cap
  pose_rate_hz: 10                # robot state messages
  stats_rate_hz: 1
  camera_width_px: 320            # the robot camera's live view: downscaled to this width,
  camera_jpeg_quality: 70         #   JPEG-coded,
  max_camera_rate_hz: 5           #   at most this often per client (it asks in Subscribe)

service:
  bind_address: 127.0.0.1         # loopback only unless changed
  port: 8080
  static_dir: web/dist            # the built browser UI
  view_token: ""                  # or FLATLAND_VIEW_TOKEN; empty: viewing needs no token
  control_token: ""               # or FLATLAND_CONTROL_TOKEN; empty: teleop disabled
  robot_token: ""                 # or FLATLAND_ROBOT_TOKEN; the robot's process on /robot; empty: closed
  allowed_origins: []             # empty: same host only
  tls_cert_file: ""               # PEM certificate chain; with tls_key_file: HTTPS/WSS only
  tls_key_file: ""                # PEM private key of tls_cert_file
  max_message_bytes: 1048576      # largest WebSocket message accepted
  max_http_body_bytes: 65536      # largest HTTP request body accepted
  max_send_queue_bytes: 8388608   # per client, before coalescing and dropping
  max_write_stall_ms: 10000       # a client that reads nothing: dropped when a write stalls this long
  request_timeout_ms: 10000       # a connection whose handshake or next request takes longer closes
  socket_send_buffer_bytes: 131072  # kernel send buffer per client (0: the kernel's); small keeps
                                  # a weak link's backlog in the server's nearest-first queue
  deadman_timeout_ms: 500         # stop the robot without fresh teleop commands (JFR 2009 section 7)
  lease_timeout_ms: 2000          # control lease lapses without heartbeat
  plan_rate_limit_per_s: 10
  max_robot_message_bytes: 16777216  # largest robot message (a SensorFrame with its images)
  robot_timeout_ms: 1000          # a robot silent this long is cut off and shown offline
  foxglove_enabled: false         # the Foxglove endpoint (foxglove.websocket.v1), view only
  foxglove_port: 8765             # its own port; address, TLS, view token as above

relay:                            # the relay tier (docs/protocol.md, "Relay"): NATS JetStream
  nats_url: ""                    # nats://HOST:4222; empty: off
  robot_id: robot                 # the map's name in NATS (flatland-relay --robot NAME)
  publish_interval_ms: 500        # the map goes out at most this often (its newest version)
  state_rate_hz: 10               # the robot's state on flatland.NAME.state
  status_rate_hz: 1               # the status JSON on flatland.NAME.status
  camera_rate_hz: 2               # the camera's newest view (JPEG) on flatland.NAME.camera; 0: off

persistence:
  state_dir: ""                   # map snapshot + journal (one fsynced record per keyframe); "" = off
  snapshot_every_keyframes: 100   # a new snapshot (and an empty journal) after this many records
  snapshot_every_journal_mb: 64   # or once the journal holds this many MiB
