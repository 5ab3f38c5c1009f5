# A project outside flexinv, built against the installed package.
cmake_minimum_required(VERSION 3.25)
project(flexinv_consumer LANGUAGES CXX)
find_package(flexinv 0.1 REQUIRED)
add_executable(flexinv_consumer main.cpp)
target_link_libraries(flexinv_consumer PRIVATE flexinv::flexinv)
