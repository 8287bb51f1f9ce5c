# The shared core: freestanding C++20 (no heap, no exceptions, no OS headers), built for the board
# and the host from the same sources.
add_library(ahrs_common STATIC src/board_status.cpp src/calibration.cpp src/calibration_record.cpp
            src/command.cpp
            src/can_layout.cpp src/gpadc.cpp src/status.cpp)
target_include_directories(ahrs_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(ahrs_common PUBLIC cxx_std_20)
target_link_libraries(ahrs_common PRIVATE ahrs_warnings)
if(NOT AHRS_TARGET_FIRMWARE)
  # Prove on the host too that common needs nothing of the OS or of exceptions.
  target_compile_options(ahrs_common PRIVATE -fno-exceptions -fno-rtti)
endif()
