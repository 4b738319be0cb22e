# A project outside the Flatland tree that uses the installed FlatlandClient package.
cmake_minimum_required(VERSION 3.22)
project(flatland_client_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(FlatlandClient 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE flatland::client)
