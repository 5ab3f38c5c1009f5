# Install the built tree into a scratch prefix and build examples/ against it
# with find_package(flexinv 0.1 REQUIRED), as run_consumer.cmake builds
# tests/consumer (same compiler and flags, read from the consumed tree's cache).
# The ctest cases example_<name> then run the programs (fixture flexinv_examples).
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
string(TOUPPER "${CONFIG}" config_upper)
load_cache(${BUILD_DIR} READ_WITH_PREFIX built_ CMAKE_CXX_FLAGS CMAKE_EXE_LINKER_FLAGS CMAKE_CXX_COMPILER
           CMAKE_CXX_COMPILER_LAUNCHER CMAKE_CXX_FLAGS_${config_upper})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples -B ${WORK_DIR}/build
                -G ${GENERATOR} -DCMAKE_BUILD_TYPE=${CONFIG} -DCMAKE_PREFIX_PATH=${prefix}
                "-DCMAKE_CXX_COMPILER=${built_CMAKE_CXX_COMPILER}"
                "-DCMAKE_CXX_COMPILER_LAUNCHER=${built_CMAKE_CXX_COMPILER_LAUNCHER}"
                "-DCMAKE_CXX_FLAGS=${built_CMAKE_CXX_FLAGS}"
                "-DCMAKE_CXX_FLAGS_${config_upper}=${built_CMAKE_CXX_FLAGS_${config_upper}}"
                "-DCMAKE_EXE_LINKER_FLAGS=${built_CMAKE_EXE_LINKER_FLAGS}"
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring examples/ against the installed package failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build -j 2 RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building examples/ against the installed package failed (${rc})")
endif()
