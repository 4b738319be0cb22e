# flatland::proto: the generated C++ of proto/flatland/v1/*.proto (the wire protocol, also
# installed with the client library); flatland::foxglove_proto: the Foxglove schemas the
# server's Foxglove endpoint speaks (proto/foxglove/*.proto); flatland::relay_proto: what the
# server puts into NATS for relays (proto/flatland/nats/v1/relay.proto).
set(FLATLAND_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${FLATLAND_PROTO_OUT})

# flatland_proto_library(TARGET NAMES...): a library of the generated C++ of proto/NAME.proto;
# the generated headers in TARGET_HEADERS.
function(flatland_proto_library target)
  set(files "")
  set(sources "")
  set(headers "")
  foreach(name ${ARGN})
    list(APPEND files ${CMAKE_CURRENT_SOURCE_DIR}/${name}.proto)
    list(APPEND sources ${FLATLAND_PROTO_OUT}/${name}.pb.cc)
    list(APPEND headers ${FLATLAND_PROTO_OUT}/${name}.pb.h)
  endforeach()
  add_custom_command(
    OUTPUT ${sources} ${headers}
    COMMAND protobuf::protoc --cpp_out=${FLATLAND_PROTO_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR}
            ${files}
    DEPENDS ${files} protobuf::protoc
    COMMENT "Generating C++ for ${target}")
  add_library(${target} ${sources})
  target_include_directories(${target} SYSTEM PUBLIC $<BUILD_INTERFACE:${FLATLAND_PROTO_OUT}>)
  target_link_libraries(${target} PUBLIC protobuf::libprotobuf)
  set(${target}_HEADERS ${headers} PARENT_SCOPE)
endfunction()

flatland_proto_library(flatland_proto flatland/v1/flatland flatland/v1/map_file)
add_library(flatland::proto ALIAS flatland_proto)
set(FLATLAND_PROTO_HEADERS ${flatland_proto_HEADERS} PARENT_SCOPE)  # installed with the client

flatland_proto_library(flatland_foxglove_proto foxglove/geometry foxglove/scene
  foxglove/point_cloud foxglove/frame_transform foxglove/compressed_image)
add_library(flatland::foxglove_proto ALIAS flatland_foxglove_proto)

flatland_proto_library(flatland_relay_proto flatland/nats/v1/relay)
target_link_libraries(flatland_relay_proto PUBLIC flatland_proto)
add_library(flatland::relay_proto ALIAS flatland_relay_proto)
