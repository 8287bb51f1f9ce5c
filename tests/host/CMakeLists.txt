add_subdirectory(core)       # the result type, the TOML reader
add_subdirectory(estimator)  # filters
add_subdirectory(eval)       # IMU CSV files, `ahrs estimate`, BROAD evaluation
add_subdirectory(cal)        # calibration fits and files
add_subdirectory(io)         # serial, SocketCAN, logs, sinks
add_subdirectory(app)        # the `ahrs` program
add_subdirectory(web)        # the live page (--http)
