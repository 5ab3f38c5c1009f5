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
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endforeach()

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
