# The ADS8344 driver against the datasheet-level emulator and against a scripted SPI fake.
ahrs_add_gtest(test_fw_ads8344
  SOURCES test_ads8344_emulator.cpp test_ads8344_scripted.cpp
  LIBS ahrs_fw_drivers ahrs_sim ahrs_hal_fake)
