# Install the built tree into a scratch prefix, then configure, build and run
# an outside project against it with find_package(flexinv 0.1 REQUIRED).
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix}
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
# The consumer is compiled and linked with the flags of the tree it consumes:
# a library built with -fsanitize=... (the asan preset) needs the sanitizer
# runtimes at link time, so an uninstrumented consumer would not link.
# The per-configuration flags too (the asan preset sets -O1 -g1 for its
# RelWithDebInfo), so the consumer is optimized as the tree is.
string(TOUPPER "${CONFIG}" config_upper)
load_cache(${BUILD_DIR} READ_WITH_PREFIX built_ CMAKE_CXX_FLAGS CMAKE_EXE_LINKER_FLAGS CMAKE_CXX_COMPILER
           CMAKE_CXX_FLAGS_${config_upper})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build
                -G ${GENERATOR} -DCMAKE_BUILD_TYPE=${CONFIG} -DCMAKE_PREFIX_PATH=${prefix}
                "-DCMAKE_CXX_COMPILER=${built_CMAKE_CXX_COMPILER}"
                "-DCMAKE_CXX_FLAGS=${built_CMAKE_CXX_FLAGS}"
                "-DCMAKE_CXX_FLAGS_${config_upper}=${built_CMAKE_CXX_FLAGS_${config_upper}}"
                "-DCMAKE_EXE_LINKER_FLAGS=${built_CMAKE_EXE_LINKER_FLAGS}"
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer project failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer project failed (${rc})")
endif()
execute_process(COMMAND ${WORK_DIR}/build/flexinv_consumer RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the consumer program failed (${rc})")
endif()

# The same program built with pkg-config alone (no CMake package): the
# flags and libraries flexinv.pc gives, static or shared as installed.
find_program(PKG_CONFIG pkg-config REQUIRED)
set(ENV{PKG_CONFIG_PATH} ${prefix}/${LIBDIR}/pkgconfig)
set(pc_args --cflags --libs)
if(NOT SHARED)
  list(APPEND pc_args --static)
endif()
execute_process(COMMAND ${PKG_CONFIG} ${pc_args} flexinv
                OUTPUT_VARIABLE pc_flags OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "pkg-config --cflags --libs flexinv failed (${rc})")
endif()
separate_arguments(pc_flags UNIX_COMMAND "${pc_flags}")
separate_arguments(extra_flags UNIX_COMMAND "${built_CMAKE_CXX_FLAGS} ${built_CMAKE_EXE_LINKER_FLAGS}")
execute_process(COMMAND ${built_CMAKE_CXX_COMPILER} ${extra_flags} ${SOURCE_DIR}/tests/consumer/main.cpp ${pc_flags}
                        -Wl,-rpath,${prefix}/${LIBDIR} -o ${WORK_DIR}/flexinv_consumer_pc
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer with pkg-config failed (${rc}): ${pc_flags}")
endif()
execute_process(COMMAND ${WORK_DIR}/flexinv_consumer_pc RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the pkg-config consumer program failed (${rc})")
endif()

# What is installed besides the library: the scenarios and the plot scripts.
foreach(f share/flexinv/scenarios/piazzi-visioli.json share/flexinv/scripts/plot.py)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "${f} is not installed")
  endif()
endforeach()
