ahrs_add_part(drivers)   # ADC driver against the emulator and a scripted SPI fake
ahrs_add_part(app)       # the sampling app with fakes
ahrs_add_part(board)     # ahrs-board-sim
ahrs_add_part(stm32)     # the cross-built image: link checks, QEMU boot
