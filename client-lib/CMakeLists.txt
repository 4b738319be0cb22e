# flatland::client: the C++ client library of the flatland.v1 WebSocket API, and flatland-cli.
add_library(flatland_client src/client.cpp src/robot_link.cpp src/transport.cpp
  src/ws_connection.cpp)
add_library(flatland::client ALIAS flatland_client)
target_include_directories(flatland_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(flatland_client PUBLIC flatland::protocol
  PRIVATE Boost::headers nlohmann_json::nlohmann_json OpenSSL::SSL flatland_warnings)
target_compile_options(flatland_client PRIVATE ${FLATLAND_IO_CODE_OPTIONS})

add_executable(flatland-cli src/cli_main.cpp)
target_link_libraries(flatland-cli PRIVATE flatland::client Boost::program_options flatland_warnings)
set_target_properties(flatland-cli PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# `cmake --install build/release --component client --prefix P` installs the library as the
# CMake package FlatlandClient: find_package(FlatlandClient) then link flatland::client.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(FLATLAND_CLIENT_TARGETS flatland_client flatland_protocol flatland_core flatland_proto
    flatland_warnings)
foreach(target flatland_protocol flatland_core)
  target_include_directories(${target} PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/flatland>)
endforeach()
target_include_directories(flatland_client PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(flatland_proto PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(flatland_client PROPERTIES EXPORT_NAME client)
set_target_properties(flatland_protocol PROPERTIES EXPORT_NAME protocol)
set_target_properties(flatland_core PROPERTIES EXPORT_NAME core)
set_target_properties(flatland_proto PROPERTIES EXPORT_NAME proto)
set_target_properties(flatland_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS ${FLATLAND_CLIENT_TARGETS} EXPORT FlatlandClientTargets COMPONENT client
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS flatland-cli COMPONENT client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/flatland/client DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/flatland
        COMPONENT client)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/server/core ${PROJECT_SOURCE_DIR}/server/protocol
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/flatland COMPONENT client
        FILES_MATCHING PATTERN "*.h")
install(FILES ${FLATLAND_PROTO_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/flatland/v1
        COMPONENT client)
install(EXPORT FlatlandClientTargets NAMESPACE flatland:: COMPONENT client
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FlatlandClient)
configure_package_config_file(FlatlandClientConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/FlatlandClientConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FlatlandClient)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/FlatlandClientConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/FlatlandClientConfig.cmake
        ${CMAKE_CURRENT_BINARY_DIR}/FlatlandClientConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FlatlandClient COMPONENT client)
