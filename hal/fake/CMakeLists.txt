# Test doubles of the HAL interfaces: scripted SPI, memory UART, queue CAN, settable clock.
file(GLOB _hal_fake_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_hal_fake_sources)
  add_library(ahrs_hal_fake STATIC ${_hal_fake_sources})
  target_include_directories(ahrs_hal_fake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(ahrs_hal_fake PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
endif()
