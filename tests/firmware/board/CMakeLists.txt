# The simulated board: scenarios and sensor model (unit), and ahrs-board-sim as a process.
find_package(tomlplusplus REQUIRED)
ahrs_add_gtest(test_fw_sensor_model
  SOURCES test_sensor_model.cpp
  LIBS ahrs_hal_linux ahrs_board_sim ahrs_common tomlplusplus::tomlplusplus)
ahrs_add_gtest(test_fw_hal_backends
  SOURCES test_hal_backends.cpp test_spi_conformance.cpp
  LIBS ahrs_hal_linux ahrs_hal_fake ahrs_common)
ahrs_add_gtest(test_fw_board_sim
  SOURCES test_board_sim.cpp
  LIBS ahrs_hal_linux ahrs_board_sim ahrs_common tomlplusplus::tomlplusplus
  LABELS integration TIMEOUT 120)
target_compile_definitions(test_fw_board_sim PRIVATE
  AHRS_BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(test_fw_board_sim ahrs-board-sim)
ahrs_add_gtest(test_fw_board_sim_can
  SOURCES test_board_sim_can.cpp
  LIBS ahrs_hal_linux ahrs_common
  LABELS can TIMEOUT 60)
target_compile_definitions(test_fw_board_sim_can PRIVATE
  AHRS_BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(test_fw_board_sim_can ahrs-board-sim)
