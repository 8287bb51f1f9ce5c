ahrs_add_part(estimator)  # filters
ahrs_add_part(eval)       # IMU CSV files, `ahrs estimate`, BROAD evaluation
ahrs_add_part(cal)        # calibration fits and files
ahrs_add_part(io)         # serial, SocketCAN, logs, sinks
ahrs_add_part(app)        # the `ahrs` program
