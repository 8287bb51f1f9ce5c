# The HAL: one conformance test per interface over every backend that runs on the host, and the
# backends' own behaviour beyond the interface.
ahrs_add_gtest(test_hal_conformance
  SOURCES test_conformance.cpp test_spi_conformance.cpp
  LIBS ahrs_hal_linux ahrs_sim ahrs_hal_fake ahrs_common)
add_subdirectory(fake)   # the test doubles
add_subdirectory(linux)  # the real Linux backends
