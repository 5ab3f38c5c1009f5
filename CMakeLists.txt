cmake_minimum_required(VERSION 3.25)
# One source of truth for the version: include/flexinv/version.hpp.
file(STRINGS include/flexinv/version.hpp flexinv_version_line
     REGEX "^#define FLEXINV_VERSION_STRING \"[0-9]+\\.[0-9]+\\.[0-9]+\"")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" flexinv_version "${flexinv_version_line}")
project(flexinv VERSION ${flexinv_version} LANGUAGES CXX
        DESCRIPTION "Exact feedforward inversion for flexible arms")

# A `pip install .` (scikit-build-core sets SKBUILD) builds the Python package
# and, unless asked, none of the tests, benchmarks or apps.
set(flexinv_default_extras ${PROJECT_IS_TOP_LEVEL})
set(flexinv_default_python OFF)
if(DEFINED SKBUILD)
  set(flexinv_default_extras OFF)
  set(flexinv_default_python ON)
endif()
option(FLEXINV_BUILD_TESTS "Build the Catch2 tests (run by ctest)" ${flexinv_default_extras})
option(FLEXINV_BUILD_BENCH "Build the Google Benchmark programs" ${flexinv_default_extras})
option(FLEXINV_BUILD_APPS "Build the scenario command-line apps" ${flexinv_default_extras})
option(FLEXINV_BUILD_PYTHON "Build the Python extension flexinv._flexinv (nanobind; see python/)" ${flexinv_default_python})
option(FLEXINV_WERROR "Treat warnings as errors on flexinv's own targets" OFF)
option(BUILD_SHARED_LIBS "Build libflexinv as a shared library (static otherwise)" OFF)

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
# The FFT inversion (kissfft butterflies in fft.cpp) and the ILC (complex 2x2
# inverses in ilc.cpp) spend their time in std::complex products and quotients.
# Under default flags GCC follows C99 Annex G: every product/quotient checks for
# a NaN result and falls back to __muldc3/__divdc3 to recover infinities.
# -fcx-fortran-rules drops only that NaN/inf recovery; division keeps Smith's
# range reduction (unlike -fcx-limited-range) and nothing else in IEEE semantics
# changes (no -ffast-math, other units keep the default). Products with finite
# results round as before; the inputs are checked finite before these units.
# Measured 5-7 % on the FLEXARM FFT/ILC benchmarks with bit-identical outputs
# (docs/manipulator_inversion.md, "Speed").
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/inversion/fft.cpp src/inversion/ilc.cpp
                              PROPERTIES COMPILE_OPTIONS -fcx-fortran-rules)
endif()
target_compile_features(flexinv PUBLIC cxx_std_20)
set_target_properties(flexinv PROPERTIES POSITION_INDEPENDENT_CODE ON
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(flexinv PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public headers include Eigen and nlohmann/json (io/json.hpp); CVODE and NLopt
# stay inside src/, so they are PRIVATE (a static libflexinv still carries them
# as link-only dependencies, which the package config then finds).
target_link_libraries(flexinv
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense
          NLopt::nlopt $<BUILD_INTERFACE:flexinv_warnings>)
# Installed apps and consumers find libflexinv.so next to them.
if(BUILD_SHARED_LIBS AND NOT DEFINED CMAKE_INSTALL_RPATH)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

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
# pkg-config: `pkg-config --cflags --libs flexinv` (add --static for libflexinv.a).
# Relocatable: the prefix is found from the .pc file's own folder.
file(RELATIVE_PATH FLEXINV_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
configure_file(cmake/flexinv.pc.in ${PROJECT_BINARY_DIR}/flexinv.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/flexinv.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
# The scenarios and the plotting scripts that read the apps' outputs.
install(DIRECTORY scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/flexinv)
install(DIRECTORY scripts/plotting DESTINATION ${CMAKE_INSTALL_DATADIR}/flexinv/scripts
        PATTERN __pycache__ EXCLUDE)
install(PROGRAMS scripts/plot.py scripts/summary_table.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/flexinv/scripts)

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
if(FLEXINV_BUILD_PYTHON)
  add_subdirectory(python)
endif()
