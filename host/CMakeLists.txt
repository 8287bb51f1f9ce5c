# Host side: core (the result type, the TOML reader), estimator (pure maths), io (sources and
# sinks), cal (calibration fits), app (the `ahrs` program).
add_subdirectory(core)
add_subdirectory(estimator)
add_subdirectory(eval)
add_subdirectory(cal)
add_subdirectory(io)
add_subdirectory(web)
add_subdirectory(app)
