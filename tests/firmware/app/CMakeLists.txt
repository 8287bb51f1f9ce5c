# The sampling app with fakes (fake clock and timer, memory UART, queue CAN, RAM flash) and the
# ADS8344 emulator behind the simulated SPI bus as its ADC. The fakes themselves: tests/hal/fake.
ahrs_add_gtest(test_fw_app
  SOURCES test_app.cpp test_calibration_store.cpp test_text_sentence.cpp test_app_links.cpp
          test_timing_model.cpp test_app_commands.cpp
  LIBS ahrs_fw_app ahrs_sim ahrs_hal_fake)
