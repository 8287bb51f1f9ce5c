# Protocol throughput (Google Benchmark; run from a release build, see docs/protocol.md).
ahrs_add_benchmark(bench_protocol SOURCES bench_protocol.cpp LIBS ahrs_common)
