# Protocol tests: $GPADC text, board status sentence, CAN layout, DBC cross-check.
ahrs_add_gtest(test_gpadc SOURCES test_gpadc.cpp LIBS ahrs_common)
ahrs_add_gtest(test_can_layout SOURCES test_can_layout.cpp LIBS ahrs_common)
ahrs_add_gtest(test_command SOURCES test_command.cpp LIBS ahrs_common)

# The DBC file checked by an independent reader: our encoder's frames (candump log lines, printed
# by can_dbc_vectors with the values it encoded) decoded by Debian's python3-canmatrix.
add_executable(can_dbc_vectors can_dbc_vectors.cpp)
target_link_libraries(can_dbc_vectors PRIVATE ahrs_common ahrs_warnings)
# Debian's interpreter: it sees the python3-* packages (a venv python3 on PATH may not). Without
# it (scripts/setup installs it) the test is still registered and reports itself skipped, which
# scripts/test (scripts/ctest-no-skip) counts as a failure.
find_program(AHRS_DEBIAN_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(AHRS_DEBIAN_PYTHON3)
  add_test(NAME protocol_dbc_canmatrix
           COMMAND ${AHRS_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/dbc_check.py
                   $<TARGET_FILE:can_dbc_vectors> ${PROJECT_SOURCE_DIR}/common/dbc/ahrs.dbc)
else()
  message(WARNING "python3 (Debian) not found: protocol_dbc_canmatrix will report itself skipped")
  add_test(NAME protocol_dbc_canmatrix
           COMMAND sh -c "echo 'SKIP: /usr/bin/python3 (Debian, with python3-canmatrix) not found; run scripts/setup' >&2; exit 77")
endif()
set_tests_properties(protocol_dbc_canmatrix PROPERTIES LABELS unit TIMEOUT 120
                     SKIP_RETURN_CODE 77)
