# The simulated board: ahrs-board-sim as a process; its simulator (sim/) unit by unit.
find_package(tomlplusplus REQUIRED)
add_subdirectory(sim)
ahrs_add_gtest(test_fw_board_sim
  SOURCES test_board_sim.cpp
  LIBS ahrs_sim ahrs_board_sim ahrs_common tomlplusplus::tomlplusplus
  LABELS integration TIMEOUT 120)
target_compile_definitions(test_fw_board_sim PRIVATE
  AHRS_BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(test_fw_board_sim ahrs-board-sim)
ahrs_add_gtest(test_fw_board_sim_can
  SOURCES test_board_sim_can.cpp
  LIBS ahrs_board_sim ahrs_hal_linux ahrs_common
  LABELS can TIMEOUT 60)
target_compile_definitions(test_fw_board_sim_can PRIVATE
  AHRS_BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(test_fw_board_sim_can ahrs-board-sim)
