# ahrs_eval: IMU CSV files in physical units (the input of `ahrs estimate`, `eval` and `plot`),
# BROAD's error metric, the filter runner behind `ahrs estimate`, BROAD trial scoring.
find_package(ZLIB REQUIRED)
add_library(ahrs_eval STATIC src/broad.cpp src/broad_metric.cpp src/imu_csv.cpp src/runner.cpp)
target_include_directories(ahrs_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_eval PUBLIC ahrs_host_core ahrs_estimator ahrs_common Eigen3::Eigen
                      PRIVATE ZLIB::ZLIB ahrs_warnings)
