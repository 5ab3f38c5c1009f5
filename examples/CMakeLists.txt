# The examples: one short program per method, built against the installed
# package like any outside project (ctest builds and runs them:
# tests/consumer/run_examples.cmake). By hand:
#   cmake --install build/release --prefix /tmp/flexinv
#   cmake -S examples -B /tmp/ex -DCMAKE_PREFIX_PATH=/tmp/flexinv && cmake --build /tmp/ex
cmake_minimum_required(VERSION 3.25)
project(flexinv_examples LANGUAGES CXX)
find_package(flexinv 0.1 REQUIRED)
foreach(name 01_min_time_inversion 02_bspline_pseudo_inversion 03_three_link_stable_inversion 04_input_shaping)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE flexinv::flexinv)
endforeach()
