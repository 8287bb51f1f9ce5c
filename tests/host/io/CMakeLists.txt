# host/io: logs, outputs, the pipeline, the configuration file, and the real termios code on ptys.
ahrs_add_gtest(host_io_logs_test SOURCES test_logs.cpp LIBS ahrs_io)
ahrs_add_gtest(host_io_output_test SOURCES test_output.cpp LIBS ahrs_io)
ahrs_add_gtest(host_io_pipeline_test SOURCES test_pipeline.cpp LIBS ahrs_io)
ahrs_add_gtest(host_io_config_test SOURCES test_config.cpp LIBS ahrs_io)
# The filter's parameters for the board's data against the board's sensor model.
ahrs_add_gtest(host_io_board_profile_test SOURCES test_board_profile.cpp LIBS ahrs_io ahrs_sim)
ahrs_add_gtest(host_io_serial_pty_test SOURCES test_serial_pty.cpp LIBS ahrs_io TIMEOUT 120)
# SocketCAN on a real vcan0 (label can: run inside user-mode Linux by can_tests_on_vcan).
ahrs_add_gtest(host_io_socketcan_test SOURCES test_socketcan.cpp LIBS ahrs_io LABELS can
               TIMEOUT 120)
# The pipeline's three parts, each alone.
ahrs_add_gtest(host_io_sample_clock_test SOURCES test_sample_clock.cpp LIBS ahrs_io)
ahrs_add_gtest(host_io_startup_null_test SOURCES test_startup_null.cpp LIBS ahrs_io)
ahrs_add_gtest(host_io_record_builder_test SOURCES test_record_builder.cpp LIBS ahrs_io)
# The option table: every FilterConfig field settable, the reference in docs/host.md current.
ahrs_add_gtest(host_io_options_test SOURCES test_options.cpp LIBS ahrs_io)
