# Build options and the compile flags every Flatland target shares.
option(FLATLAND_BUILD_TESTS "Build the tests and benchmarks" ON)
option(FLATLAND_WERROR "Treat warnings in Flatland's own code as errors" OFF)
set(FLATLAND_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
set_property(CACHE FLATLAND_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")
option(FLATLAND_FUZZ "Build the libFuzzer targets (clang; every target gets coverage, ASan, UBSan)" OFF)
option(FLATLAND_SANITIZER_SUBSET "Build only the tests CI runs under the sanitizer of this build" OFF)

# Never -march=native: Debian's PCL is built for generic x86-64 and Eigen's alignment
# assumptions must match it, or binaries crash.
find_program(FLATLAND_CCACHE ccache)
if(FLATLAND_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${FLATLAND_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FLATLAND_CCACHE})
endif()

if(FLATLAND_SANITIZE)
  if(NOT FLATLAND_SANITIZE MATCHES "^(address,undefined|address|undefined|thread)$")
    message(FATAL_ERROR "FLATLAND_SANITIZE must be 'address,undefined' or 'thread', got '${FLATLAND_SANITIZE}'")
  endif()
  add_compile_options(-fsanitize=${FLATLAND_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FLATLAND_SANITIZE})
endif()

if(FLATLAND_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FLATLAND_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Network code (Beast's templates) under the sanitizers is compile-bound and, when it runs,
# I/O-bound: the client library took 200 s to compile at -O1 and 77 s at -O0. The sanitizer
# subsets build it, the service module and the tests themselves at -O0; the computing modules
# stay at -O1.
set(FLATLAND_IO_CODE_OPTIONS "")
if(FLATLAND_SANITIZER_SUBSET)
  set(FLATLAND_IO_CODE_OPTIONS -O0)
endif()

# Warnings for our own targets only (generated and third-party code is left alone).
add_library(flatland_warnings INTERFACE)
target_compile_options(flatland_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(FLATLAND_WERROR)
  target_compile_options(flatland_warnings INTERFACE -Werror)
endif()

# flatland_module(NAME SOURCES... DEPS...) : one library target per server module,
# exported as flatland::NAME, public headers at the module folder root.
function(flatland_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(flatland_${name} ${ARG_SOURCES})
  add_library(flatland::${name} ALIAS flatland_${name})
  target_include_directories(flatland_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/server>)
  target_link_libraries(flatland_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS} flatland_warnings)
endfunction()
