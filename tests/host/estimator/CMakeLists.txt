# Estimator tests: sensor-simulator scenarios (the held-out failure classes among them), Jacobian
# check, robustness, BROAD replay.
find_package(ZLIB REQUIRED)
ahrs_add_gtest(test_estimator
  SOURCES test_frames.cpp test_scenarios.cpp test_paper.cpp test_robustness.cpp
          test_failure_classes.cpp test_smoother.cpp
  LIBS ahrs_estimator)
ahrs_add_gtest(test_estimator_broad
  SOURCES test_broad.cpp
  LIBS ahrs_estimator ZLIB::ZLIB
  LABELS slow TIMEOUT 600)
# Tuning/report tool (not a test): per-trial BROAD figures of every filter.
add_executable(est_broad_runner broad_runner.cpp)
target_link_libraries(est_broad_runner PRIVATE ahrs_estimator ZLIB::ZLIB ahrs_warnings)
target_compile_definitions(est_broad_runner PRIVATE AHRS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
