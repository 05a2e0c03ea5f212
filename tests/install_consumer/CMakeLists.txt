# A project outside scara-balance that finds the installed package and links the model and the plant.
cmake_minimum_required(VERSION 3.25)
project(scara_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(scara REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE scara::scara)
