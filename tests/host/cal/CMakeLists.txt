# Host calibration: the TOML file (schema v1), the fits beyond the paper, the codes CSV.
ahrs_add_gtest(test_cal_file SOURCES test_calibration_file.cpp test_code_csv.cpp
               LIBS ahrs_cal ahrs_common)
ahrs_add_gtest(test_cal_fits SOURCES test_fits.cpp LIBS ahrs_cal ahrs_common Eigen3::Eigen)
ahrs_add_gtest(test_cal_cli SOURCES test_cal_cli.cpp LIBS ahrs_cal ahrs_common Eigen3::Eigen
               LABELS integration)
target_compile_definitions(test_cal_cli PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>")
add_dependencies(test_cal_cli ahrs)
# The guided calibration against the simulated board on a pty (real time: about 90 s).
ahrs_add_gtest(test_guided_cal SOURCES test_guided_cal.cpp
               LIBS ahrs_cal ahrs_sim ahrs_board_sim ahrs_common
               LABELS integration TIMEOUT 300)
target_compile_definitions(test_guided_cal PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>"
                           AHRS_BOARD_SIM="$<TARGET_FILE:ahrs-board-sim>")
add_dependencies(test_guided_cal ahrs ahrs-board-sim)
