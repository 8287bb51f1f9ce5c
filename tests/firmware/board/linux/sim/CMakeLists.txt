# The simulator: scenarios and sensor model (with the scenario file parser of the board
# simulator), and the UART line's timing.
ahrs_add_gtest(test_fw_sim
  SOURCES test_sensor_model.cpp test_uart_line.cpp
  LIBS ahrs_sim ahrs_board_sim ahrs_hal_fake ahrs_common tomlplusplus::tomlplusplus)
