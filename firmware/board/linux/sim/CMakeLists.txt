# ahrs_sim: the simulator behind ahrs-board-sim (host only). Motion scenarios, the sensor model
# (true motion -> sensor voltages), the ADS8344 emulator behind a simulated SPI bus, the UART line
# model, and simulated time (clock, sample timer, software watchdog). None of it is a HAL backend
# of real hardware; the real Linux backends are hal/linux.
add_library(ahrs_sim STATIC src/ads8344_emulator.cpp src/scenario.cpp src/sensor_model.cpp
            src/simulated_spi.cpp src/uart_line.cpp)
target_include_directories(ahrs_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_sim PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
