# The attitude filters: pure maths on fixed-size Eigen types, no I/O, no allocation per sample.
add_library(ahrs_estimator STATIC
  src/frames.cpp
  src/sample_gate.cpp
  src/gyro.cpp
  src/paper.cpp
  src/mekf.cpp
  src/mekf_smoother.cpp
  src/butterworth.cpp)
target_include_directories(ahrs_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ahrs_estimator PUBLIC Eigen3::Eigen ahrs_common PRIVATE ahrs_warnings)
target_compile_features(ahrs_estimator PUBLIC cxx_std_20)
