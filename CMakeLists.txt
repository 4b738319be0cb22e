cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's CMake config pulls in VTK, whose MPI target needs MPI::MPI_C.
project(flatland VERSION 0.1.0 DESCRIPTION "Real-time semantic 3D terrain mapping" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FlatlandOptions)
include(FlatlandDependencies)

enable_testing()

add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client-lib)
add_subdirectory(client-py)
if(FLATLAND_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(FLATLAND_BUILD_TESTS)
  add_subdirectory(tests)
endif()
