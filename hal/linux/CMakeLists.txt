# Real Linux backends of the HAL interfaces (termios serial, pty, SocketCAN, monotonic clock) and
# the emulated ADC chip behind a simulated SPI bus. One library; every src/*.cpp is part of it.
file(GLOB _hal_linux_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_hal_linux_sources)
  add_library(ahrs_hal_linux STATIC ${_hal_linux_sources})
  target_include_directories(ahrs_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(ahrs_hal_linux PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
endif()
