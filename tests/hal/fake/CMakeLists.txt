# The test doubles: fake time (timer, watchdog), memory UART, RAM flash, queue CAN.
ahrs_add_gtest(test_hal_fake SOURCES test_fakes.cpp LIBS ahrs_hal_fake ahrs_common)
