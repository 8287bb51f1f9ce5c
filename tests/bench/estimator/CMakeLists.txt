# Per-sample cost of each filter and of the `ahrs estimate` row path on a BROAD trial in memory.
ahrs_add_benchmark(bench_estimator
  SOURCES bench_estimator.cpp
  LIBS ahrs_eval ahrs_estimator)
