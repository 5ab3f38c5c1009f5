# The Python extension flexinv._flexinv (nanobind), linked to the same
# libflexinv target the C++ build makes: one set of flags and dependencies.
# Built by `pip install .` (scikit-build-core, see pyproject.toml) or by any
# CMake build with -DFLEXINV_BUILD_PYTHON=ON (docs/python.md).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT DEFINED nanobind_DIR)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_DIR)
endif()
find_package(nanobind CONFIG REQUIRED)

# One translation unit per paper / folder, so an edit rebuilds one of them.
file(GLOB FLEXINV_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NOMINSIZE: the project's -O flags, not nanobind's default -Os (the templates instantiated here
# are solver code: -Os made the min-time search 1.8x and the CA solve 3x slower).
nanobind_add_module(_flexinv NB_STATIC NOMINSIZE ${FLEXINV_PY_SOURCES})
target_link_libraries(_flexinv PRIVATE flexinv::flexinv flexinv_warnings)
# nanobind's own headers are not ours: keep -Wpedantic/-Werror on our code only.
get_target_property(flexinv_nb_inc nanobind-static INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(_flexinv SYSTEM PRIVATE ${flexinv_nb_inc})
# The wheel carries libflexinv.so (shared builds) next to the extension.
set_target_properties(_flexinv PROPERTIES INSTALL_RPATH "$ORIGIN")

# Type stubs (nanobind's stubgen) so that editors complete the names.
nanobind_add_stub(_flexinv_stub MODULE _flexinv OUTPUT _flexinv.pyi
                  PYTHON_PATH $<TARGET_FILE_DIR:_flexinv> DEPENDS _flexinv MARKER_FILE py.typed)

install(TARGETS _flexinv LIBRARY DESTINATION flexinv COMPONENT python)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_flexinv.pyi ${CMAKE_CURRENT_BINARY_DIR}/py.typed
        DESTINATION flexinv COMPONENT python)
if(BUILD_SHARED_LIBS)
  install(TARGETS flexinv LIBRARY DESTINATION flexinv COMPONENT python NAMELINK_SKIP)
endif()
