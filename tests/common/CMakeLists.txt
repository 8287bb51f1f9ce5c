ahrs_add_gtest(test_status SOURCES test_status.cpp LIBS ahrs_common)
