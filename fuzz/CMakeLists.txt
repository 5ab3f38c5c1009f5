# Fuzz targets, one per scenario reader (apps/*_scenario.hpp, and for
# flexinv-compare src/compare/schema.cpp via fuzz/compare_reader.hpp): the
# reading and validation step of each app, without its computing. A project of its own so
# it can be built with another compiler and sanitizer flags (scripts/fuzz):
#   clang: cmake -S fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++          (libFuzzer)
#   g++:   cmake -S fuzz -B build/fuzz -DFLEXINV_FUZZ_ENGINE=standalone      (fuzz/standalone_main.cpp)
# Each target takes libFuzzer's options; the standalone driver takes
# `-max_total_time=S CORPUS_DIR...` (mutates the seeds for S seconds) or files to replay.
cmake_minimum_required(VERSION 3.25)
project(flexinv_fuzz LANGUAGES CXX)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)

if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(default_engine libfuzzer)
else()
  set(default_engine standalone)
endif()
set(FLEXINV_FUZZ_ENGINE ${default_engine} CACHE STRING "libfuzzer (clang) or standalone (any compiler)")
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

set(root ${CMAKE_CURRENT_SOURCE_DIR}/..)
# Only the compiled I/O parts of flexinv and the scenario layer's readers
# (src/scenario/plant.cpp; the settings readers are headers): the readers need
# nothing else (src/scenario/plant_build.cpp and arm.cpp build models: not here).
add_library(flexinv_fuzz_io STATIC ${root}/src/io/json.cpp ${root}/src/io/schema.cpp ${root}/src/version.cpp
            ${root}/src/scenario/plant.cpp ${root}/src/compare/schema.cpp)
target_include_directories(flexinv_fuzz_io PUBLIC ${root}/include ${root}/apps ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexinv_fuzz_io PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(flexinv_fuzz_io PUBLIC cxx_std_20)
target_compile_options(flexinv_fuzz_io PUBLIC -g -O1 ${sanitizers})
target_link_options(flexinv_fuzz_io PUBLIC ${sanitizers})

foreach(app optimal_inversion bspline_pseudoinversion manipulator_inversion compare)
  add_executable(fuzz_${app} scenario_target.cpp)
  if(app STREQUAL "compare")
    set(header compare_reader.hpp)
    set(ns compare_reader)
  else()
    set(header ${app}_scenario.hpp)
    set(ns ${app})
  endif()
  target_compile_definitions(fuzz_${app} PRIVATE FLEXINV_FUZZ_HEADER="${header}"
                             FLEXINV_FUZZ_NAMESPACE=${ns} FLEXINV_FUZZ_SCENARIOS="${root}/scenarios")
  target_link_libraries(fuzz_${app} PRIVATE flexinv_fuzz_io)
  if(FLEXINV_FUZZ_ENGINE STREQUAL "libfuzzer")
    target_compile_options(fuzz_${app} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${app} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${app} PRIVATE standalone_main.cpp)
  endif()
endforeach()
