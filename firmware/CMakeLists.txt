# Firmware: the ADC driver, the sampling app, and the boards that wire concrete backends.
add_subdirectory(drivers)
add_subdirectory(app)
if(AHRS_TARGET_FIRMWARE)
  add_subdirectory(board/stm32f405)
else()
  add_subdirectory(board/linux)
endif()
