# The `ahrs` program: thin wiring of subcommands (one file each, cmd_<name>.cpp).
find_package(CLI11 REQUIRED)
file(GLOB _cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(ahrs main.cpp ${_cmd_sources})
target_include_directories(ahrs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ahrs PRIVATE CLI11::CLI11 ahrs_common ahrs_warnings)
# Every host library that exists links in; the parts land one issue at a time.
foreach(_lib ahrs_estimator ahrs_eval ahrs_cal ahrs_io ahrs_hal_linux)
  if(TARGET ${_lib})
    target_link_libraries(ahrs PRIVATE ${_lib})
  endif()
endforeach()
install(TARGETS ahrs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
