# host/core: the result type's message format and the TOML reader every TOML file goes through.
ahrs_add_gtest(host_core_expected_test SOURCES test_expected.cpp LIBS ahrs_host_core)
ahrs_add_gtest(host_core_toml_reader_test SOURCES test_toml_reader.cpp LIBS ahrs_host_core)
ahrs_add_gtest(host_core_output_file_test SOURCES test_output_file.cpp LIBS ahrs_host_core)
