# Every third-party dependency is found here and nowhere else.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(draco REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(OpenSSL 3 REQUIRED)  # TLS for the server and the client library
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d video videoio)
find_package(OpenCV 4 QUIET COMPONENTS rgbd)  # contrib: only the odometry benchmark's peer
find_package(PkgConfig REQUIRED)
pkg_check_modules(OPENNI2 REQUIRED IMPORTED_TARGET libopenni2)  # RGB-D cameras (openni2:)
# NATS with JetStream (key-value) for the relay tier; by pkg-config, as Debian's CMake files
# name a static library the package does not ship.
pkg_check_modules(NATS REQUIRED IMPORTED_TARGET libnats>=3.3)

# PCL's config pulls in VTK (hence project(... C CXX)); only the components we use.
find_package(PCL 1.12 REQUIRED COMPONENTS common io sample_consensus segmentation surface features
             search kdtree filters)
add_library(flatland_pcl INTERFACE)
target_include_directories(flatland_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(flatland_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(flatland_pcl INTERFACE ${PCL_DEFINITIONS})
add_library(flatland::pcl ALIAS flatland_pcl)

find_package(ompl 1.5 REQUIRED)
add_library(flatland_ompl INTERFACE)
target_include_directories(flatland_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
target_link_libraries(flatland_ompl INTERFACE ${OMPL_LIBRARIES})
add_library(flatland::ompl ALIAS flatland_ompl)

find_package(Ceres 2 REQUIRED)

add_library(flatland_opencv INTERFACE)
target_include_directories(flatland_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(flatland_opencv INTERFACE ${OpenCV_LIBS})
add_library(flatland::opencv ALIAS flatland_opencv)

if(FLATLAND_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

# yaml-cpp 0.7 on Debian exports the plain target name only.
if(TARGET yaml-cpp AND NOT TARGET yaml-cpp::yaml-cpp)
  add_library(yaml-cpp::yaml-cpp ALIAS yaml-cpp)
endif()
