# The live page's cost to the estimator: replay throughput with no page, a page without clients
# and a page with one stalled client (Google Benchmark, not a CTest test).
ahrs_add_benchmark(bench_live_page SOURCES bench_live_page.cpp LIBS ahrs_web ahrs_io)
