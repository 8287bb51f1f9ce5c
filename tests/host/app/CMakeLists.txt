# The `ahrs` program end to end on this machine: error paths, replay determinism, live vs replay
# against the simulated board (ahrs-board-sim on a pty).
ahrs_add_gtest(host_app_cli_test SOURCES test_cli.cpp LIBS ahrs_common TIMEOUT 240)
target_compile_definitions(host_app_cli_test PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>"
                                                     BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(host_app_cli_test ahrs ahrs-board-sim)

# Issue 12's data loss: same-file refusal, outputs replaced only when complete, full disks.
ahrs_add_gtest(host_app_data_safety_test SOURCES test_data_safety.cpp LIBS ahrs_common TIMEOUT 120)
target_compile_definitions(host_app_data_safety_test PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>"
                                                             BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(host_app_data_safety_test ahrs ahrs-board-sim)

# Issue 12's exits and values: flag ranges, refused flags, summaries, a lost link at the end.
ahrs_add_gtest(host_app_truthful_exits_test SOURCES test_truthful_exits.cpp LIBS ahrs_io TIMEOUT 120)
target_compile_definitions(host_app_truthful_exits_test PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>"
                                                                BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(host_app_truthful_exits_test ahrs ahrs-board-sim)

# The guided calibration's CAN path (`calibrate gyro --can vcan0 --write-board`) on a real vcan0:
# label can, run inside user-mode Linux by can_tests_on_vcan. About 10 s.
ahrs_add_gtest(host_app_guided_cal_can_test SOURCES test_guided_cal_can.cpp
               LIBS ahrs_cal ahrs_sim ahrs_board_sim ahrs_common LABELS can TIMEOUT 120)
target_compile_definitions(host_app_guided_cal_can_test PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>"
                                                                BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(host_app_guided_cal_can_test ahrs ahrs-board-sim)
