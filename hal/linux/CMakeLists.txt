# Real Linux backends of the HAL interfaces: termios serial ports and ptys, SocketCAN, the
# monotonic clock, a writer on a file descriptor, a flash page kept in a file.
add_library(ahrs_hal_linux STATIC src/fd_writer.cpp src/file_flash.cpp src/monotonic_clock.cpp
            src/serial_port.cpp src/socketcan.cpp)
target_include_directories(ahrs_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_hal_linux PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
