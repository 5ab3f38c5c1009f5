# One executable per apps/NN_name.cpp, named flexinv-name (underscores become
# dashes): apps/01_optimal_inversion.cpp -> flexinv-optimal-inversion.
find_package(CLI11 REQUIRED)
file(GLOB FLEXINV_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(src IN LISTS FLEXINV_APP_SOURCES)
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^[0-9][0-9]_" "" stem ${stem})
  string(REPLACE "_" "-" stem ${stem})
  set(name flexinv-${stem})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE flexinv::flexinv CLI11::CLI11 flexinv_warnings)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
