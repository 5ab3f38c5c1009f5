# One Catch2 executable per test file, named after its path:
# tests/lti/polynomial.cpp -> test_lti_polynomial. Tests mirror the header tree.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(flexinv_catch_main STATIC support/catch_main.cpp)
target_link_libraries(flexinv_catch_main PUBLIC Catch2::Catch2)
target_compile_features(flexinv_catch_main PUBLIC cxx_std_20)

file(GLOB_RECURSE FLEXINV_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER FLEXINV_TEST_SOURCES EXCLUDE REGEX "/(support|consumer)/")
foreach(src IN LISTS FLEXINV_TEST_SOURCES)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  string(REGEX REPLACE "\\.cpp$" "" name ${rel})
  string(REPLACE "/" "_" name "test_${name}")
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE flexinv::flexinv flexinv_catch_main flexinv_warnings)
  target_compile_definitions(${name} PRIVATE
    FLEXINV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # --warn NoTests: a case whose name ctest cannot pass back to Catch (a ";" splits it)
  # fails instead of passing with no test run
  catch_discover_tests(${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests)
endforeach()

# The app tests spawn the apps: when they are part of the build a missing binary
# fails them (FLEXINV_APPS_BUILT); without FLEXINV_BUILD_APPS they are skipped.
if(FLEXINV_BUILD_APPS)
  foreach(t test_apps_run_apps test_apps_compare)
    target_compile_definitions(${t} PRIVATE FLEXINV_APPS_BUILT=1)
  endforeach()
endif()

# tests/sim/cvode.cpp runs stock CVODE beside sim::integrate (bit-for-bit check
# of the wrapper's own error weights and N_Vector operations).
target_link_libraries(test_sim_cvode PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial
                      SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense)

# The installed package, used by an outside project (tests/consumer).
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_check
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCONFIG=$<CONFIG>
    -DSHARED=${BUILD_SHARED_LIBS}
    -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_find_package PROPERTIES TIMEOUT 600)

# The examples (examples/), built against the installed package and run: one
# ctest case builds them (fixture setup), one per program runs it and fails on
# a non-zero exit (each program checks its own figures).
set(FLEXINV_EXAMPLES 01_min_time_inversion 02_bspline_pseudo_inversion 03_three_link_stable_inversion
                     04_input_shaping)
add_test(NAME examples_build
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/examples_check
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCONFIG=$<CONFIG>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_examples.cmake)
set_tests_properties(examples_build PROPERTIES TIMEOUT 900 FIXTURES_SETUP flexinv_examples)
foreach(name IN LISTS FLEXINV_EXAMPLES)
  add_test(NAME example_${name} COMMAND ${CMAKE_CURRENT_BINARY_DIR}/examples_check/build/${name})
  set_tests_properties(example_${name} PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED flexinv_examples)
endforeach()
