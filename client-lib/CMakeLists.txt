# flatland::client: the C++ client library of the flatland.v1 WebSocket API, and flatland-cli.
add_library(flatland_client src/client.cpp)
add_library(flatland::client ALIAS flatland_client)
target_include_directories(flatland_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(flatland_client PUBLIC flatland::protocol
  PRIVATE Boost::headers nlohmann_json::nlohmann_json flatland_warnings)

add_executable(flatland-cli src/cli_main.cpp)
target_link_libraries(flatland-cli PRIVATE flatland::client Boost::program_options flatland_warnings)
set_target_properties(flatland-cli PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
