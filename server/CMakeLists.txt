# One library target per module, linking what it includes; dependencies point one way
# (docs/design.md, checked by tests/layout_test.sh): app -> service -> {streaming, planning};
# relay -> streaming; app -> relay; streaming -> {mapping, protocol} -> core; app -> {odometry, stereo} -> sensors -> core;
# evaluation (scoring what the others produce, the benchmark report, flatland-eval) -> all.
flatland_module(core
  SOURCES core/status.cpp core/log.cpp core/config.cpp core/metrics.cpp core/pose.cpp
          core/plane.cpp core/convex_polygon.cpp core/cell_key.cpp core/text_file.cpp core/rmsac.cpp
          core/allocator.cpp core/threads.cpp core/random_hex.cpp
  DEPS Eigen3::Eigen yaml-cpp::yaml-cpp spdlog::spdlog Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# RMSAC's scoring loops are `omp simd` reductions: vectorised, without the OpenMP runtime.
set_source_files_properties(core/rmsac.cpp PROPERTIES COMPILE_OPTIONS -fopenmp-simd)

flatland_module(sensors
  SOURCES sensors/sensors_config.cpp sensors/camera.cpp sensors/frame_source.cpp
          sensors/synthetic_world.cpp sensors/renderer.cpp sensors/trajectory.cpp
          sensors/image_codec.cpp sensors/internal/mat_images.cpp
          sensors/synthetic_source.cpp sensors/rgbd_sources.cpp sensors/stereo_sources.cpp
          sensors/euroc_source.cpp sensors/stereo_calibration.cpp sensors/stereo_rectifier.cpp
          sensors/gst_source.cpp sensors/openni2_source.cpp sensors/pcd_source.cpp sensors/internal/dataset_io.cpp
          sensors/internal/indexed_source.cpp
  DEPS flatland::core
  PRIVATE_DEPS flatland::opencv flatland::pcl PkgConfig::OPENNI2)
if(FLATLAND_SANITIZER_SUBSET AND NOT FLATLAND_SANITIZE STREQUAL "thread")
  # The synthetic worlds' per-pixel ray casting, under ASan, UBSan and the fuzzers' coverage,
  # took 20 times its time and most of every synthetic test's: it is the tests' camera, built
  # uninstrumented there (its threads stay under TSan).
  set_source_files_properties(sensors/renderer.cpp PROPERTIES COMPILE_OPTIONS "-O2;-fno-sanitize=all")
endif()
flatland_module(stereo SOURCES stereo/stereo_config.cpp stereo/stereo_matcher.cpp stereo/internal/disparity_bands.cpp stereo/stereo_evaluation.cpp
  DEPS flatland::sensors PRIVATE_DEPS flatland::opencv)
flatland_module(odometry SOURCES odometry/odometry_config.cpp odometry/trajectory_evaluation.cpp
  odometry/floor_alignment.cpp odometry/gravity_tilt_filter.cpp odometry/rgbd_icp.cpp odometry/visual_odometry.cpp
  odometry/pose_graph.cpp odometry/place_recognition.cpp odometry/loop_closure.cpp
  DEPS flatland::sensors PRIVATE_DEPS flatland::opencv Ceres::ceres)
flatland_module(mapping
  SOURCES mapping/mapping_config.cpp mapping/local_model.cpp mapping/polygon_map.cpp
          mapping/map_refinement.cpp mapping/label_graph.cpp mapping/map_file.cpp mapping/map_repose.cpp
          mapping/map_journal.cpp mapping/internal/stored_cell.cpp
  DEPS flatland::core PRIVATE_DEPS flatland::proto Boost::headers nlohmann_json::nlohmann_json)
flatland_module(planning SOURCES planning/planning_config.cpp planning/robot_profile.cpp
  planning/plan_follower.cpp
  planning/terrain.cpp planning/execution_cost.cpp planning/astar_planner.cpp
  planning/ompl_planner.cpp planning/stairs_planner.cpp planning/transition_graph.cpp
  planning/multi_region_planner.cpp planning/early_termination.cpp
  DEPS flatland::core PRIVATE_DEPS flatland::ompl)
flatland_module(protocol SOURCES protocol/geometry_codec.cpp protocol/map_replica.cpp
  protocol/range_coder.cpp protocol/lattice_cells.cpp protocol/lattice_polygon_code.cpp
  protocol/lattice_point_code.cpp protocol/plan_json.cpp protocol/pose_proto.cpp
  DEPS flatland::core flatland::proto PRIVATE_DEPS draco::draco nlohmann_json::nlohmann_json)
flatland_module(streaming SOURCES streaming/streaming_config.cpp streaming/map_streamer.cpp
  DEPS flatland::mapping flatland::protocol)
flatland_module(service SOURCES service/service_config.cpp service/http_server.cpp
  service/plan_json.cpp service/plan_proto.cpp service/teleop_lease.cpp service/client_messages.cpp service/robot_session.cpp
  service/hub.cpp service/server_state.cpp service/ws_session.cpp service/foxglove_scene.cpp
  service/foxglove_session.cpp
  DEPS flatland::streaming flatland::planning nlohmann_json::nlohmann_json Boost::headers
  OpenSSL::SSL PRIVATE_DEPS flatland::foxglove_proto)
target_compile_options(flatland_service PRIVATE ${FLATLAND_IO_CODE_OPTIONS})

flatland_module(relay SOURCES relay/relay_config.cpp relay/nats_client.cpp relay/server_relay.cpp
  relay/replicated_map.cpp relay/relayed_robot.cpp relay/plan_job.cpp
  relay/remote_sessions.cpp relay/teleop_forwarder.cpp
  DEPS flatland::service flatland::relay_proto nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::NATS)

configure_file(app/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/app/version.h @ONLY)
flatland_module(app SOURCES app/app_config.cpp app/command_line.cpp
  app/flatland_home.cpp app/frame_trace.cpp app/frontend_stage.cpp app/loop_closure_stage.cpp
  app/internal/sensor_messages.cpp app/mapper_stage.cpp app/persistence_stage.cpp app/pipeline.cpp
  app/internal/camera_preview.cpp app/robot_frame_source.cpp app/sim_body.cpp app/sim_imu.cpp app/sim_robot.cpp
  app/source_stage.cpp
  app/trajectory_log.cpp app/world_correction.cpp app/planner_service.cpp
  app/state_identity.cpp
  app/terrain_snapshot.cpp app/local_map_service.cpp
  DEPS flatland::service flatland::relay flatland::odometry flatland::stereo flatland::client
  Boost::program_options
  PRIVATE_DEPS flatland::opencv)
target_include_directories(flatland_app PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)

flatland_module(evaluation SOURCES evaluation/label_evaluation.cpp evaluation/terrain_evaluation.cpp
  evaluation/bench_report.cpp
  DEPS flatland::mapping flatland::sensors flatland::app)

add_executable(flatland-server app/server_main.cpp)
target_link_libraries(flatland-server PRIVATE flatland::app flatland_warnings)
set_target_properties(flatland-server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(flatland-relay app/relay_main.cpp)
target_link_libraries(flatland-relay PRIVATE flatland::app flatland_warnings)
set_target_properties(flatland-relay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(flatland-robot app/robot_main.cpp)
target_link_libraries(flatland-robot PRIVATE flatland::app flatland::client Boost::program_options
                                             flatland_warnings)
set_target_properties(flatland-robot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(flatland-calibrate app/calibrate_main.cpp)
target_link_libraries(flatland-calibrate PRIVATE flatland::sensors Boost::program_options
                                                 nlohmann_json::nlohmann_json flatland_warnings)
set_target_properties(flatland-calibrate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(flatland-eval evaluation/eval_main.cpp)
target_link_libraries(flatland-eval PRIVATE flatland::evaluation flatland_warnings)
set_target_properties(flatland-eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# `cmake --install` puts the server and flatland-eval in bin/, and what they read by relative
# paths (config/, the built UI) in share/flatland/, their home there (app/flatland_home.h).
include(GNUInstallDirs)
install(TARGETS flatland-server flatland-relay flatland-eval flatland-robot flatland-calibrate COMPONENT server
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ COMPONENT server
  DESTINATION ${CMAKE_INSTALL_DATADIR}/flatland/config)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/dist/ COMPONENT server OPTIONAL
  DESTINATION ${CMAKE_INSTALL_DATADIR}/flatland/web/dist)
