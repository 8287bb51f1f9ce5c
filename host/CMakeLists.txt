# Host side: estimator (pure maths), io (sources and sinks), cal (calibration fits), app (the
# `ahrs` program).
ahrs_add_part(estimator)
ahrs_add_part(eval)
ahrs_add_part(cal)
ahrs_add_part(io)
ahrs_add_part(app)
