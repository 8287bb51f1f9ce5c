ahrs_add_gtest(test_status SOURCES test_status.cpp LIBS ahrs_common)
add_subdirectory(protocol)     # $GPADC text and CAN layout
add_subdirectory(calibration)  # fixed-point calibration and the calibration record
