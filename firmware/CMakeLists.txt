# Firmware: the ADC driver, the sampling app, and the boards that wire concrete backends.
ahrs_add_part(drivers)
ahrs_add_part(app)
if(AHRS_TARGET_FIRMWARE)
  ahrs_add_part(board/stm32f405)
else()
  ahrs_add_part(board/linux)
endif()
