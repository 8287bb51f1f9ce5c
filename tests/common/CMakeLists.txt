ahrs_add_gtest(test_status SOURCES test_status.cpp LIBS ahrs_common)
ahrs_add_part(protocol)     # $GPADC text and CAN layout
ahrs_add_part(calibration)  # fixed-point calibration and the calibration record
