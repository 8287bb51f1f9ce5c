# ahrs_cal: calibration on the host. The calibration file (TOML schema v1) and the fits beyond the
# paper (six-position accelerometer least squares, magnetometer ellipsoid). The fixed-point step
# itself is common/ (the same code as on the board).
add_library(ahrs_cal STATIC
  src/calibration_file.cpp
  src/host_calibration.cpp
  src/fits.cpp
  src/code_csv.cpp
  src/record_file.cpp
  src/coverage.cpp)
target_include_directories(ahrs_cal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_cal PUBLIC ahrs_host_core ahrs_common PRIVATE Eigen3::Eigen ahrs_warnings)
