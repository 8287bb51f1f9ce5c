# The real Linux backends beyond the conformance test (termios serial and SocketCAN are tested
# with the host's sources in tests/host/io, and on vcan in tests/integration).
ahrs_add_gtest(test_hal_linux SOURCES test_fd_writer.cpp LIBS ahrs_hal_linux ahrs_common)
