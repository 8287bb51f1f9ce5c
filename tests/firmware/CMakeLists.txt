add_subdirectory(drivers)          # ADC driver against the emulator and a scripted SPI fake
add_subdirectory(app)              # the sampling app with fakes
add_subdirectory(board/linux)      # ahrs-board-sim and its simulator (sim/)
add_subdirectory(board/stm32f405)  # the cross-built image: link checks, QEMU boot
