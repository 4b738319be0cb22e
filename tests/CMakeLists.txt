include(GoogleTest)

# A sanitizer build that CI runs (FLATLAND_SANITIZER_SUBSET: the fuzz build for ASan + UBSan, the
# TSan build) builds only the tests given a filter for its sanitizer, and runs only the gtest
# cases the filter selects: instrumented, the cases run 4 to 10 times slower, so the end-to-end
# cases that map whole worlds for minutes are left to the release build's run.
if(FLATLAND_SANITIZER_SUBSET)
  if(FLATLAND_SANITIZE STREQUAL "thread")
    set(flatland_subset TSAN)
  elseif(FLATLAND_FUZZ OR FLATLAND_SANITIZE MATCHES "address")
    set(flatland_subset ASAN)
  else()
    message(FATAL_ERROR "FLATLAND_SANITIZER_SUBSET needs FLATLAND_FUZZ or FLATLAND_SANITIZE")
  endif()
endif()

# flatland_test(NAME LABEL SOURCES... DEPS... [ASAN filter] [TSAN filter] [NEEDS_SERVER]
#               [PROPERTIES...]): a GoogleTest binary discovered by CTest. ASAN / TSAN: the gtest
# filter of its cases that run in the sanitizer subsets ("*" for all). NEEDS_SERVER: it starts
# bin/flatland-server. PROPERTIES: more CTest properties of every case.
function(flatland_test name label)
  cmake_parse_arguments(ARG "NEEDS_SERVER" "ASAN;TSAN" "SOURCES;DEPS;PROPERTIES" ${ARGN})
  set(filter "*")
  if(flatland_subset)
    set(filter "${ARG_${flatland_subset}}")
    if(NOT filter)
      return()
    endif()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main
                                        flatland_warnings)
  target_compile_definitions(${name} PRIVATE
    FLATLAND_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FLATLAND_BINARY_DIR="${PROJECT_BINARY_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${FLATLAND_IO_CODE_OPTIONS})
  if(ARG_NEEDS_SERVER)
    add_dependencies(${name} flatland-server)
  endif()
  # A sanitizer subset lists its cases when ctest runs, under the sanitizer options it sets.
  set(discovery POST_BUILD)
  if(flatland_subset)
    set(discovery PRE_TEST)
  endif()
  gtest_discover_tests(${name} TEST_FILTER "${filter}" DISCOVERY_MODE ${discovery}
    PROPERTIES LABELS ${label} ${ARG_PROPERTIES} DISCOVERY_TIMEOUT 60)
endfunction()

# The layout and dependency rules of docs/design.md.
if(NOT flatland_subset)
  add_test(NAME layout COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout_test.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(layout PROPERTIES LABELS unit)
  # The locked web toolchain runs on the Node.js Debian 12 ships.
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME web_node
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/web_node_test.py
            ${PROJECT_SOURCE_DIR}/web/package-lock.json)
  set_tests_properties(web_node PROPERTIES LABELS unit)
endif()

flatland_test(core_test unit
  SOURCES core/status_test.cpp core/config_test.cpp core/metrics_test.cpp core/pose_test.cpp
          core/plane_test.cpp core/convex_polygon_test.cpp core/cell_key_test.cpp
          core/bounded_queue_test.cpp core/flat_index_test.cpp core/random_hex_test.cpp
  DEPS flatland::core ASAN "*" TSAN "BoundedQueueTest.*:MetricsTest.*")
flatland_test(proto_test unit SOURCES proto/proto_roundtrip_test.cpp DEPS flatland::proto ASAN "*")
flatland_test(app_test unit SOURCES app/app_config_test.cpp app/bench_report_test.cpp
  app/sim_body_test.cpp app/sim_imu_test.cpp
  app/command_line_test.cpp app/planner_service_test.cpp app/state_identity_test.cpp
  app/terrain_evaluation_test.cpp
  DEPS flatland::app flatland::evaluation NEEDS_SERVER ASAN "*:-*StreetStereoGetsItsProfile*")
flatland_test(pipeline_test integration SOURCES app/pipeline_test.cpp
  DEPS flatland::app flatland::evaluation
  ASAN "PipelineTest.LivePacing*" TSAN "PipelineTest.LivePacing*")
flatland_test(service_test integration SOURCES service/http_server_test.cpp service/plan_json_test.cpp
  service/ws_bad_input_test.cpp service/teleop_lease_test.cpp service/foxglove_scene_test.cpp
  service/teleop_joystick_test.cpp
  DEPS flatland::service flatland::foxglove_proto ASAN "*" TSAN "*")
flatland_test(sensors_test unit SOURCES sensors/synthetic_test.cpp sensors/openni2_source_test.cpp
  DEPS flatland::sensors ASAN "-SyntheticTest.ImuMatchesTrajectory:OpenNi2SourceTest.*")
flatland_test(datasets_test realdata SOURCES sensors/datasets_test.cpp
  sensors/stereo_calibration_test.cpp sensors/gst_source_test.cpp
  DEPS flatland::sensors flatland::opencv nlohmann_json::nlohmann_json
  ASAN "-SevenScenesTest.ReadsTheDevClip:StereoCalibrationTest.TheCommandLine*:GstSourceTest.*")
if(TARGET datasets_test)
  add_dependencies(datasets_test flatland-calibrate)
endif()
flatland_test(stereo_test unit SOURCES stereo/stereo_test.cpp stereo/disparity_bands_test.cpp
  DEPS flatland::stereo flatland::opencv ASAN "*")
flatland_test(server_process_test integration SOURCES app/server_process_test.cpp
  DEPS Boost::headers nlohmann_json::nlohmann_json Threads::Threads NEEDS_SERVER
  ASAN "*.ServesStatusWhileReplaying*" TSAN "*.ServesStatusWhileReplaying*")
flatland_test(persistence_test integration SOURCES app/persistence_test.cpp DEPS flatland::mapping
  NEEDS_SERVER)
flatland_test(bad_input_test integration SOURCES app/bad_input_test.cpp
  DEPS flatland::client Boost::headers nlohmann_json::nlohmann_json Threads::Threads NEEDS_SERVER
  ASAN "*")
flatland_test(robot_link_test integration SOURCES app/robot_link_test.cpp
  DEPS flatland::app flatland::client Boost::headers nlohmann_json::nlohmann_json
  Threads::Threads NEEDS_SERVER ASAN "*.BadFrames*:*.ASilentRobot*"
  TSAN "*.BadFrames*:*.TheLeaseHolder*")
# The simulated robot runs in real time, as a robot does: its walks and climbs are closed-loop
# (frames, mapping, planning, motion at 30 Hz), so its cases run alone, each with the machine
# to itself, as a robot's server has its own.
flatland_test(sim_robot_test integration SOURCES app/sim_robot_test.cpp
  DEPS flatland::client Boost::headers nlohmann_json::nlohmann_json Threads::Threads NEEDS_SERVER
  PROPERTIES RUN_SERIAL TRUE)
if(TARGET robot_link_test)
  add_dependencies(robot_link_test flatland-robot)
endif()
flatland_test(odometry_test unit SOURCES odometry/trajectory_evaluation_test.cpp
  odometry/floor_alignment_test.cpp odometry/visual_odometry_test.cpp odometry/pose_graph_test.cpp
  odometry/place_recognition_test.cpp odometry/gravity_tilt_filter_test.cpp
  DEPS flatland::odometry
  ASAN "AteTest.*:RpeTest.*:TrajectoryFileTest.*:FloorAlignmentTest.*:KeyframeGateTest.*:PoseGraphTest.*:PlaceRecognitionTest.*:RgbdIcpTest.RecoversTheMotion*")
flatland_test(loop_closure_test integration SOURCES odometry/loop_closure_test.cpp
  DEPS flatland::odometry)
flatland_test(mapping_test unit SOURCES mapping/polygon_map_test.cpp mapping/label_graph_test.cpp
  mapping/local_model_test.cpp mapping/map_file_test.cpp mapping/map_repose_test.cpp
  mapping/map_journal_test.cpp
  DEPS flatland::mapping flatland::evaluation flatland::stereo
  ASAN "LabelGraphTest.*:*LabelGraphUpdateTest.*:PolygonMapTest.MemoryBytes*:RmsacTest.*:DecomposeTest.*:PolygonMapUnitTest.*:MapFileTest.*:MapJournalTest.*")
flatland_test(odometry_realdata_test realdata SOURCES odometry/visual_odometry_realdata_test.cpp
  DEPS flatland::odometry flatland::stereo)
# The planning tests' processes share the synthetic worlds they map (planning/terrain_maps.h)
# through a folder that each ctest run starts empty.
set(mapped_worlds ${PROJECT_BINARY_DIR}/mapped_worlds)
add_test(NAME planning_mapped_worlds_reset COMMAND ${CMAKE_COMMAND} -E rm -rf ${mapped_worlds})
set_tests_properties(planning_mapped_worlds_reset PROPERTIES FIXTURES_SETUP mapped_worlds)
flatland_test(planning_test unit SOURCES planning/terrain_test.cpp planning/astar_planner_test.cpp
  planning/plan_follower_test.cpp
  planning/multi_region_planner_test.cpp
  DEPS flatland::app
  ASAN "RobotProfileTest.*:TerrainTest.*:RlsCostModelTest.*"
  PROPERTIES FIXTURES_REQUIRED mapped_worlds ENVIRONMENT FLATLAND_MAPPED_WORLDS=${mapped_worlds})
flatland_test(streaming_test unit SOURCES streaming/streaming_test.cpp
  DEPS flatland::streaming flatland::stereo nlohmann_json::nlohmann_json
  ASAN "LatticeCodeTest.*:Codecs/*:MapStreamerTest.Replica*")
flatland_test(client_test integration SOURCES client/client_test.cpp
  DEPS flatland::client flatland::mapping Boost::headers NEEDS_SERVER
  ASAN "*.Tls*")
flatland_test(load_test integration SOURCES client/load_test.cpp DEPS flatland::client flatland::streaming Boost::headers
  NEEDS_SERVER)
flatland_test(relay_records_test unit SOURCES relay/relay_records_test.cpp DEPS flatland::relay
  ASAN "*")
# Real-time replays whose uplink is compared across runs: alone, so that another test's load
# does not make the server drop frames (and map something else).
flatland_test(relay_test integration SOURCES relay/relay_test.cpp
  DEPS flatland::client Boost::headers nlohmann_json::nlohmann_json NEEDS_SERVER
  PROPERTIES RUN_SERIAL TRUE)
if(TARGET relay_test)
  add_dependencies(relay_test flatland-relay)
endif()
flatland_test(map_service_test integration SOURCES client/map_service_contract_test.cpp
  DEPS flatland::app flatland::client ASAN "*" TSAN "*")
if(FLATLAND_SANITIZER_SUBSET)
  return()  # no benchmarks, package consumer or browser tests in a sanitizer subset
endif()

add_test(NAME client_package_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/client/consumer
          -P ${CMAKE_CURRENT_SOURCE_DIR}/client/consumer_test.cmake)
set_tests_properties(client_package_consumer PROPERTIES LABELS integration TIMEOUT 300)
add_test(NAME server_install
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/app/server_install_test.cmake)
set_tests_properties(server_install PROPERTIES LABELS integration TIMEOUT 300)

# The Python client (client-py/) with Debian's interpreter, against real servers.
add_test(NAME client_py
  COMMAND ${FLATLAND_PYTHON3} -m pytest -q -rs -p no:cacheprovider
          ${PROJECT_SOURCE_DIR}/client-py/tests)
set_tests_properties(client_py PROPERTIES LABELS integration TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${FLATLAND_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;FLATLAND_SERVER=${PROJECT_BINARY_DIR}/bin/flatland-server;FLATLAND_SOURCE_DIR=${PROJECT_SOURCE_DIR};FLATLAND_TEST_LOGS=${PROJECT_BINARY_DIR}")

# The browser UI (web/, built by ./flatland build): Vitest unit tests, and the end-to-end test
# in Debian's Chromium against a real flatland-server (screenshots in build/<type>/e2e/).
find_program(FLATLAND_NODE node)
if(FLATLAND_NODE AND EXISTS ${PROJECT_SOURCE_DIR}/web/package.json)
  add_test(NAME web_unit COMMAND npm --prefix ${PROJECT_SOURCE_DIR}/web run --silent test)
  set_tests_properties(web_unit PROPERTIES LABELS unit TIMEOUT 300)
  # flatland_browser_test(NAME SCRIPT TIMEOUT_S): a web/e2e script against the built server,
  # alone (the browser and the server share the cores), screenshots in build/<type>/e2e/.
  function(flatland_browser_test name script timeout_s)
    add_test(NAME ${name}
      COMMAND ${FLATLAND_NODE} ${PROJECT_SOURCE_DIR}/web/e2e/${script}
              --server ${PROJECT_BINARY_DIR}/bin/flatland-server --root ${PROJECT_SOURCE_DIR}
              --out ${PROJECT_BINARY_DIR}/e2e
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
    set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT ${timeout_s} RUN_SERIAL TRUE)
  endfunction()
  flatland_browser_test(web_e2e run.js 300)
  # Driving the simulated robot towards and up the two_level flight from the browser.
  flatland_browser_test(web_sim_stairs sim_stairs.js 420)
  # The Foxglove endpoint with Foxglove's own client (@foxglove/ws-protocol, @foxglove/schemas).
  add_test(NAME web_foxglove
    COMMAND ${FLATLAND_NODE} ${PROJECT_SOURCE_DIR}/web/e2e/foxglove.js
            --server ${PROJECT_BINARY_DIR}/bin/flatland-server --root ${PROJECT_SOURCE_DIR}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(web_foxglove PROPERTIES LABELS integration TIMEOUT 300)
endif()

# flatland_bench(NAME SOURCES... DEPS...): a Google Benchmark binary in bin/, run by ./flatland bench.
function(flatland_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} bench/bench_allocator.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} flatland::core benchmark::benchmark
                        flatland_warnings)
  target_compile_definitions(${name} PRIVATE FLATLAND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

flatland_bench(bench_sensors SOURCES bench/bench_sensors.cpp DEPS flatland::sensors)
flatland_bench(bench_stereo SOURCES bench/bench_stereo.cpp DEPS flatland::app flatland::opencv)
flatland_bench(bench_mapping SOURCES bench/bench_mapping.cpp DEPS flatland::mapping flatland::stereo
  flatland::pcl)
if(TARGET opencv_rgbd)
  flatland_bench(bench_odometry SOURCES bench/bench_odometry.cpp DEPS flatland::odometry opencv_rgbd flatland::opencv)
endif()
flatland_bench(bench_planning SOURCES bench/bench_planning.cpp DEPS flatland::app)
flatland_bench(bench_streaming SOURCES bench/bench_streaming.cpp
  DEPS flatland::app flatland::client draco::draco zstd Boost::headers)
flatland_bench(bench_load SOURCES bench/bench_load.cpp DEPS flatland::client Boost::headers GTest::gtest)
target_compile_definitions(bench_load PRIVATE FLATLAND_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(bench_load flatland-server)
flatland_bench(bench_relay SOURCES bench/bench_relay.cpp DEPS flatland::client Boost::headers
  nlohmann_json::nlohmann_json GTest::gtest)
target_compile_definitions(bench_relay PRIVATE FLATLAND_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(bench_relay flatland-server flatland-relay)
flatland_bench(bench_loop SOURCES bench/bench_loop.cpp DEPS flatland::app GTest::gtest)
target_compile_definitions(bench_loop PRIVATE FLATLAND_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(bench_loop flatland-server)
