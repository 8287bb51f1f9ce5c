# `ahrs replay` throughput on a long 1 kHz raw log (Google Benchmark, not a CTest test).
ahrs_add_benchmark(bench_replay SOURCES bench_replay.cpp LIBS ahrs_io)
