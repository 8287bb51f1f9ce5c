# Frame sources and sinks: serial, SocketCAN, raw and candump logs, IMU CSV files, outputs.
# One library; every src/*.cpp is part of it.
find_package(ZLIB REQUIRED)
file(GLOB _io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_io_sources)
  add_library(ahrs_io STATIC ${_io_sources})
  target_include_directories(ahrs_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(ahrs_io PUBLIC ahrs_common ZLIB::ZLIB PRIVATE ahrs_warnings)
  foreach(_lib ahrs_hal_linux ahrs_estimator ahrs_cal)
    if(TARGET ${_lib})
      target_link_libraries(ahrs_io PUBLIC ${_lib})
    endif()
  endforeach()
endif()
