# Frame sources and sinks: serial, SocketCAN, raw and candump logs, IMU CSV files, outputs; the
# pipeline (decode -> calibrate -> estimate), the session (the C++ API) and the TOML config file.
# One library; every src/*.cpp is part of it.
find_package(ZLIB REQUIRED)
find_package(tomlplusplus REQUIRED)
file(GLOB _io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_io_sources)
  add_library(ahrs_io STATIC ${_io_sources})
  target_include_directories(ahrs_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(ahrs_io PUBLIC ahrs_common ZLIB::ZLIB PRIVATE tomlplusplus::tomlplusplus
                        ahrs_warnings)
  foreach(_lib ahrs_hal_linux ahrs_estimator ahrs_cal)
    if(TARGET ${_lib})
      target_link_libraries(ahrs_io PUBLIC ${_lib})
    endif()
  endforeach()

  # The embedding example (built with the tree, so CI keeps it compiling).
  if(TARGET ahrs_estimator AND TARGET ahrs_cal AND TARGET ahrs_hal_linux)
    add_executable(ahrs_embed_example examples/embed_example.cpp)
    target_link_libraries(ahrs_embed_example PRIVATE ahrs_io ahrs_warnings)
  endif()
endif()
