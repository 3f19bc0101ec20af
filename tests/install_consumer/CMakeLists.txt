# A separate project that uses an installed nmc through find_package(nmc).
cmake_minimum_required(VERSION 3.18)
project(nmc_install_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(nmc 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE nmc::decoder)
add_executable(consumer_remesh main_remesh.cpp)
target_link_libraries(consumer_remesh PRIVATE nmc::remesh)
