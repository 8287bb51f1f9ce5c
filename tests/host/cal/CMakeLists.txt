# Host calibration: the TOML file (schema v1), the fits beyond the paper, the codes CSV.
ahrs_add_gtest(test_cal_file SOURCES test_calibration_file.cpp test_code_csv.cpp
               LIBS ahrs_cal ahrs_common)
ahrs_add_gtest(test_cal_fits SOURCES test_fits.cpp LIBS ahrs_cal ahrs_common Eigen3::Eigen)
ahrs_add_gtest(test_cal_cli SOURCES test_cal_cli.cpp LIBS ahrs_cal ahrs_common Eigen3::Eigen
               LABELS integration)
target_compile_definitions(test_cal_cli PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>")
add_dependencies(test_cal_cli ahrs)
