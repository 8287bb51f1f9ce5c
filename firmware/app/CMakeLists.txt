# The sensor-board application (sampling, frames, status, calibration record, watchdog).
# Freestanding: built for the STM32F405 and for ahrs-board-sim from the same sources.
add_library(ahrs_fw_app STATIC src/app.cpp src/app_commands.cpp src/calibration_store.cpp
            src/text_sentence.cpp)
target_include_directories(ahrs_fw_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_fw_app PUBLIC ahrs_fw_drivers ahrs_hal ahrs_common PRIVATE ahrs_warnings)
if(NOT AHRS_TARGET_FIRMWARE)
  # Prove on the host that this code needs no exceptions; RTTI stays on in sanitized builds, whose
  # UBSan vptr check needs the typeinfo of classes with virtual functions.
  if(NOT AHRS_SANITIZE)
    target_compile_options(ahrs_fw_app PRIVATE -fno-rtti)
  endif()
  target_compile_options(ahrs_fw_app PRIVATE -fno-exceptions)
endif()
