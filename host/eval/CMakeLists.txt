# ahrs_eval: BROAD's error metric, the filter runner behind `ahrs estimate`, BROAD trial scoring.
# Needs the estimator (filters) and io (IMU CSV files; host/io comes later in host/CMakeLists.txt
# but always exists, since it holds src/imu_csv.cpp).
if(NOT TARGET ahrs_estimator)
  message(STATUS "host/eval: ahrs_estimator missing, ahrs_eval not built")
  return()
endif()
file(GLOB _eval_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(ahrs_eval STATIC ${_eval_sources})
target_include_directories(ahrs_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_eval PUBLIC ahrs_estimator ahrs_io Eigen3::Eigen PRIVATE ahrs_warnings)
