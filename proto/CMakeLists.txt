# flatland::proto: the generated C++ of proto/flatland/v1/*.proto.
set(FLATLAND_PROTO_NAMES flatland map_file)
set(FLATLAND_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${FLATLAND_PROTO_OUT})
set(FLATLAND_PROTO_FILES "")
set(FLATLAND_PROTO_SOURCES "")
set(FLATLAND_PROTO_HEADERS "")
foreach(name ${FLATLAND_PROTO_NAMES})
  list(APPEND FLATLAND_PROTO_FILES ${CMAKE_CURRENT_SOURCE_DIR}/flatland/v1/${name}.proto)
  list(APPEND FLATLAND_PROTO_SOURCES ${FLATLAND_PROTO_OUT}/flatland/v1/${name}.pb.cc)
  list(APPEND FLATLAND_PROTO_HEADERS ${FLATLAND_PROTO_OUT}/flatland/v1/${name}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${FLATLAND_PROTO_SOURCES} ${FLATLAND_PROTO_HEADERS}
  COMMAND protobuf::protoc --cpp_out=${FLATLAND_PROTO_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR}
          ${FLATLAND_PROTO_FILES}
  DEPENDS ${FLATLAND_PROTO_FILES} protobuf::protoc
  COMMENT "Generating C++ from proto/flatland/v1")
add_library(flatland_proto ${FLATLAND_PROTO_SOURCES})
add_library(flatland::proto ALIAS flatland_proto)
target_include_directories(flatland_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${FLATLAND_PROTO_OUT}>)
target_link_libraries(flatland_proto PUBLIC protobuf::libprotobuf)
set(FLATLAND_PROTO_HEADERS ${FLATLAND_PROTO_HEADERS} PARENT_SCOPE)  # installed with the client
