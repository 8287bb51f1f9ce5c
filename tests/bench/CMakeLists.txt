# Google Benchmark executables (not CTest tests); scripts/bench runs them.
add_subdirectory(protocol)
add_subdirectory(estimator)
add_subdirectory(replay)
add_subdirectory(web)
