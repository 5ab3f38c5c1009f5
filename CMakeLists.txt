cmake_minimum_required(VERSION 3.25)
project(flexinv VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Exact feedforward inversion for flexible arms")

option(FLEXINV_BUILD_TESTS "Build the Catch2 tests (run by ctest)" ${PROJECT_IS_TOP_LEVEL})
option(FLEXINV_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(FLEXINV_BUILD_APPS "Build the scenario command-line apps" ${PROJECT_IS_TOP_LEVEL})
option(FLEXINV_WERROR "Treat warnings as errors on flexinv's own targets" OFF)

include(GNUInstallDirs)  # before any use of CMAKE_INSTALL_INCLUDEDIR below

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode nvecserial sunlinsoldense sunmatrixdense)
find_package(NLopt 2.7 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Warnings for the project's own targets only (never global, never exported).
add_library(flexinv_warnings INTERFACE)
target_compile_options(flexinv_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${FLEXINV_WERROR}>:-Werror>)
# GCC 12 reports -Wuse-after-free inside Eigen's aligned_free once inlined into
# our code (a known false positive; -isystem does not silence middle-end
# warnings). Keep it a warning-free build without hiding our own diagnostics.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
  target_compile_options(flexinv_warnings INTERFACE -Wno-use-after-free)
endif()

# The library: templates in include/flexinv, compiled parts (CVODE, NLopt,
# JSON/CSV I/O, double instantiations) in src/.
file(GLOB_RECURSE FLEXINV_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(flexinv ${FLEXINV_SOURCES})
add_library(flexinv::flexinv ALIAS flexinv)
target_compile_features(flexinv PUBLIC cxx_std_20)
set_target_properties(flexinv PROPERTIES POSITION_INDEPENDENT_CODE ON
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(flexinv PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(flexinv
  PUBLIC Eigen3::Eigen
         SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense
         NLopt::nlopt nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:flexinv_warnings>)

# Install and export: find_package(flexinv 0.1 REQUIRED) + flexinv::flexinv.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/flexinv DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS flexinv EXPORT flexinvTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(FLEXINV_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/flexinv)
install(EXPORT flexinvTargets NAMESPACE flexinv:: DESTINATION ${FLEXINV_CMAKE_DIR})
configure_package_config_file(cmake/flexinvConfig.cmake.in
  ${PROJECT_BINARY_DIR}/flexinvConfig.cmake INSTALL_DESTINATION ${FLEXINV_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/flexinvConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/flexinvConfig.cmake
              ${PROJECT_BINARY_DIR}/flexinvConfigVersion.cmake
        DESTINATION ${FLEXINV_CMAKE_DIR})

if(PROJECT_IS_TOP_LEVEL AND FLEXINV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PROJECT_IS_TOP_LEVEL AND FLEXINV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PROJECT_IS_TOP_LEVEL AND FLEXINV_BUILD_APPS)
  add_subdirectory(apps)
endif()
