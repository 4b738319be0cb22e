# libFuzzer targets (configure with clang and -DFLATLAND_FUZZ=ON; ./flatland fuzz does it).
# Each target's seed corpus lands in corpus/NAME of this build folder; the `fuzzers` target
# builds them all.
add_custom_target(fuzzers)

# flatland_fuzzer(NAME SOURCES... DEPS...)
function(flatland_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} flatland_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE FLATLAND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  add_dependencies(fuzzers ${name})
endfunction()

set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(corpus ${PROJECT_BINARY_DIR}/corpus)

flatland_fuzzer(fuzz_config SOURCES fuzz_config.cpp DEPS flatland::app)
flatland_fuzzer(fuzz_flmap SOURCES fuzz_flmap.cpp DEPS flatland::mapping)
flatland_fuzzer(fuzz_journal SOURCES fuzz_journal.cpp DEPS flatland::mapping)
flatland_fuzzer(fuzz_datasets SOURCES fuzz_datasets.cpp DEPS flatland::sensors flatland::opencv)
target_compile_definitions(fuzz_datasets PRIVATE FLATLAND_FUZZ_DATASET_SEEDS="${seeds}/datasets")
flatland_fuzzer(fuzz_client_message SOURCES fuzz_client_message.cpp DEPS flatland::app)
flatland_fuzzer(fuzz_geometry_chunk SOURCES fuzz_geometry_chunk.cpp DEPS flatland::protocol)

# Seed corpora: the text ones as they are (plus the shipped configuration), the protobuf
# messages encoded from their text format by protoc.
add_custom_target(fuzz_corpus
  COMMAND ${CMAKE_COMMAND} -E make_directory ${corpus}/config ${corpus}/client_message
          ${corpus}/geometry_chunk
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${seeds}/datasets ${corpus}/datasets
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${seeds}/flmap ${corpus}/flmap
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${seeds}/journal ${corpus}/journal
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${seeds}/config ${corpus}/config
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/config/default.yaml ${corpus}/config/
  COMMAND ${CMAKE_COMMAND} -DPROTOC=$<TARGET_FILE:protobuf::protoc>
          -DPROTO_DIR=${PROJECT_SOURCE_DIR}/proto -DMESSAGE=flatland.v1.ClientMessage
          -DSEEDS=${seeds}/client_message -DOUT=${corpus}/client_message
          -P ${CMAKE_CURRENT_SOURCE_DIR}/encode_seeds.cmake
  COMMAND ${CMAKE_COMMAND} -DPROTOC=$<TARGET_FILE:protobuf::protoc>
          -DPROTO_DIR=${PROJECT_SOURCE_DIR}/proto -DMESSAGE=flatland.v1.GeometryChunk
          -DSEEDS=${seeds}/geometry_chunk -DOUT=${corpus}/geometry_chunk
          -P ${CMAKE_CURRENT_SOURCE_DIR}/encode_seeds.cmake
  COMMENT "fuzz seed corpora")
add_dependencies(fuzzers fuzz_corpus)
