# Device drivers of the sensor board (the ADS8344 ADC over the SPI interface). Freestanding: built
# for the STM32F405 and for the host from the same sources.
add_library(ahrs_fw_drivers STATIC src/ads8344.cpp)
target_include_directories(ahrs_fw_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_fw_drivers PUBLIC ahrs_hal ahrs_common PRIVATE ahrs_warnings)
if(NOT AHRS_TARGET_FIRMWARE)
  # Prove on the host that this code needs no exceptions; RTTI stays on in sanitized builds, whose
  # UBSan vptr check needs the typeinfo of classes with virtual functions.
  if(NOT AHRS_SANITIZE)
    target_compile_options(ahrs_fw_drivers PRIVATE -fno-rtti)
  endif()
  target_compile_options(ahrs_fw_drivers PRIVATE -fno-exceptions)
endif()
