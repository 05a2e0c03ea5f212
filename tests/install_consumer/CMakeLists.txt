# A project outside scara-balance that finds the installed package: `consumer` links the whole library (the
# model and the plant), `ocp_consumer` the optimal-control module alone.
cmake_minimum_required(VERSION 3.25)
project(scara_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(scara REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE scara::scara)
add_executable(ocp_consumer ocp_main.cc)
target_link_libraries(ocp_consumer PRIVATE scara::ocp)
