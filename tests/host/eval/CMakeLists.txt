# IMU CSV files, BROAD's metric, the filter runner, `ahrs estimate` as a process, BROAD replay.
find_package(ZLIB REQUIRED)
ahrs_add_gtest(eval_imu_csv_test SOURCES test_imu_csv.cpp LIBS ahrs_eval ZLIB::ZLIB)
ahrs_add_gtest(eval_metric_test SOURCES test_broad_metric.cpp test_runner.cpp LIBS ahrs_eval)
ahrs_add_gtest(eval_broad_replay_test SOURCES test_broad_replay.cpp LIBS ahrs_eval)
ahrs_add_gtest(eval_estimate_cli_test SOURCES test_estimate_cli.cpp LIBS ahrs_eval)
target_compile_definitions(eval_estimate_cli_test PRIVATE AHRS_BIN="$<TARGET_FILE:ahrs>")
add_dependencies(eval_estimate_cli_test ahrs)
