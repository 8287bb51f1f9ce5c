# Google Benchmark executables (not CTest tests); scripts/bench runs them.
ahrs_add_part(protocol)
ahrs_add_part(estimator)
ahrs_add_part(replay)
