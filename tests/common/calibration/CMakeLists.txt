# Fixed-point calibration (exhaustive over all 65536 codes) and the flash calibration record.
ahrs_add_gtest(test_calibration SOURCES test_calibration.cpp test_gyro_null.cpp LIBS ahrs_common)
ahrs_add_gtest(test_calibration_record SOURCES test_calibration_record.cpp LIBS ahrs_common)
ahrs_add_benchmark(bench_calibration SOURCES bench_calibration.cpp LIBS ahrs_common)
