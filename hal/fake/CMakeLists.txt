# Test doubles of the HAL interfaces: scripted SPI, memory UART, queue CAN, settable clock.
add_library(ahrs_hal_fake STATIC src/fake_time.cpp src/memory_flash.cpp src/memory_uart.cpp
            src/queue_can.cpp src/scripted_spi.cpp src/deferred_spi.cpp)
target_include_directories(ahrs_hal_fake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_hal_fake PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
