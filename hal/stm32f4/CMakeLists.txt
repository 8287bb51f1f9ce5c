# Register-level STM32F405 backends of the HAL interfaces (hal/include). Cross builds only.
add_library(ahrs_hal_stm32f4 STATIC
  src/can.cpp
  src/clock_tree.cpp
  src/flash_sector.cpp
  src/gpio.cpp
  src/spi_master.cpp
  src/timers.cpp
  src/usart.cpp
  src/watchdog.cpp)
target_include_directories(ahrs_hal_stm32f4 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_hal_stm32f4 PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
