# The Python client as the build uses it: the package and its generated protocol modules in
# <build>/python, importable with PYTHONPATH=<build>/python (tests, examples). Users install it
# with `pip install ./client-py` instead (setup.py generates the same modules).
set(FLATLAND_PYTHON_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set(package_dir ${PROJECT_BINARY_DIR}/python/flatland_client)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flatland_client/*.py)
file(WRITE ${package_dir}/_proto/__init__.py "\"\"\"Generated from proto/flatland/v1.\"\"\"\n")
set(outputs ${package_dir}/_proto/flatland_pb2.py)
foreach(source ${sources})
  get_filename_component(name ${source} NAME)
  list(APPEND outputs ${package_dir}/${name})
endforeach()
set(proto ${PROJECT_SOURCE_DIR}/proto/flatland/v1/flatland.proto)
add_custom_command(
  OUTPUT ${outputs}
  COMMAND ${CMAKE_COMMAND} -E copy ${sources} ${package_dir}
  COMMAND protobuf::protoc -I${PROJECT_SOURCE_DIR}/proto/flatland/v1
          --python_out=${package_dir}/_proto ${proto}
  DEPENDS ${sources} ${proto} protobuf::protoc
  COMMENT "Python client in ${PROJECT_BINARY_DIR}/python")
add_custom_target(flatland_client_py ALL DEPENDS ${outputs})

# Debian's interpreter sees Debian's python3-websockets, -protobuf and -pytest; a python3
# first on PATH may be another one that does not.
find_program(FLATLAND_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FLATLAND_PYTHON3)
  find_program(FLATLAND_PYTHON3 python3 REQUIRED)
endif()
set(FLATLAND_PYTHON3 ${FLATLAND_PYTHON3} PARENT_SCOPE)
