# Per-sample cost of each filter on a BROAD trial held in memory.
find_package(ZLIB REQUIRED)
ahrs_add_benchmark(bench_estimator
  SOURCES bench_estimator.cpp
  LIBS ahrs_estimator ZLIB::ZLIB)
target_include_directories(bench_estimator PRIVATE ${PROJECT_SOURCE_DIR}/tests/host/estimator)
