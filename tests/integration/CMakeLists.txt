# End-to-end tests: real processes (ahrs-board-sim, ahrs, can-utils, python-can) over real
# interfaces (ptys, SocketCAN vcan0).
#
# Labels:
#   integration  pty and file based; run directly
#   can          need a real vcan0; NOT run directly by scripts/test (this kernel and CI's have no
#                CAN) but inside user-mode Linux by the test can_tests_on_vcan below, or directly
#                where the kernel has vcan. A plain `ctest` on a kernel without CAN skips them.
#   uml          can_tests_on_vcan itself
#
# The runner: tests/integration/uml/run-in-uml (see docs/operations.md).

set(AHRS_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Debian's python3 (sees python3-can, python3-canmatrix, python3-numpy)")
set(AHRS_UML_RUNNER ${CMAKE_CURRENT_SOURCE_DIR}/uml/run-in-uml)
# Bounds of the CAN run: the whole user-mode Linux run, and each CAN test inside it.
set(AHRS_CAN_RUN_TIMEOUT 1500 CACHE STRING "Seconds for the whole CAN test run (boot included)")
set(AHRS_CAN_TEST_TIMEOUT 300 CACHE STRING "Seconds for each CAN test inside the run")

# ahrs_add_script_test(NAME COMMAND cmd args... [LABELS l...] [TIMEOUT s])
# A script test; exit code 77 means skipped (with the reason on stderr).
function(ahrs_add_script_test name)
  cmake_parse_arguments(S "" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
  if(NOT S_TIMEOUT)
    set(S_TIMEOUT 120)
  endif()
  if(NOT S_LABELS)
    set(S_LABELS integration)
  endif()
  add_test(NAME ${name} COMMAND ${S_COMMAND})
  set_tests_properties(${name} PROPERTIES LABELS "${S_LABELS}" TIMEOUT ${S_TIMEOUT}
                                          SKIP_RETURN_CODE 77)
endfunction()

# --- CAN on a real vcan0 ------------------------------------------------------------------------
ahrs_add_script_test(can_utils_on_vcan
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/can_utils_vcan_test.sh LABELS can TIMEOUT 60)

ahrs_add_gtest(socketcan_vcan_test SOURCES test_socketcan_vcan.cpp LABELS can TIMEOUT 60)

# Runs every `can` test of this build tree on a real vcan0: directly where this kernel has vcan,
# else inside user-mode Linux. A failure inside fails this test, and its output shows here; so
# does a test inside that did not run (skipped): there vcan0 is guaranteed, nothing may skip
# (scripts/ctest-no-skip).
# The inner ctest reads the whole tree through a CTestTestfile of its own directory, so that its
# Testing/ logs do not clobber those of the outer ctest that runs at the same time.
set(_can_run_dir ${CMAKE_CURRENT_BINARY_DIR}/can-run)
file(WRITE ${_can_run_dir}/CTestTestfile.cmake
     "# All tests of the build tree, for the inner ctest of can_tests_on_vcan.\n"
     "subdirs(\"${CMAKE_BINARY_DIR}\")\n")
add_test(NAME can_tests_on_vcan
  COMMAND ${AHRS_UML_RUNNER} --timeout ${AHRS_CAN_RUN_TIMEOUT} --
          ${PROJECT_SOURCE_DIR}/scripts/ctest-no-skip
          ${CMAKE_CTEST_COMMAND} --test-dir ${_can_run_dir} -L "^can$" --output-on-failure
          --no-tests=error --timeout ${AHRS_CAN_TEST_TIMEOUT})
math(EXPR _can_outer_timeout "${AHRS_CAN_RUN_TIMEOUT} + 60")
set_tests_properties(can_tests_on_vcan PROPERTIES LABELS uml TIMEOUT ${_can_outer_timeout})

# Our CAN decoder (common/) over a candump log, as JSON lines: compared in the end-to-end tests
# with an independent decoder (python-can + canmatrix reading common/dbc/ahrs.dbc).
add_executable(can_decode_log can_decode_log.cpp)
target_link_libraries(can_decode_log PRIVATE ahrs_common ahrs_warnings)

# --- The simulated board to the host, real processes ---------------------------------------------
set(_e2e_bins --board $<TARGET_FILE:ahrs-board-sim> --ahrs $<TARGET_FILE:ahrs>)
foreach(_form checked paper)
  ahrs_add_script_test(e2e_serial_${_form}
    COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_serial_e2e.py ${_e2e_bins}
            --form ${_form} --duration 40
    LABELS integration TIMEOUT 180)
endforeach()
# The command channel on a pty: an empty flash file, write-calibration and read-back, the board
# restarted on its flash file, `ahrs run` on the board's own record (attitude as
# e2e_serial_checked), `ahrs board set --rate 200` adopted by the host; a refusal, a silent device
# and a read-back that differs each exit 1.
ahrs_add_script_test(e2e_board_control
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_board_control.py ${_e2e_bins}
  LABELS integration TIMEOUT 180)
# The same on vcan0: the command sentences segmented into CAN frames.
ahrs_add_script_test(e2e_board_control_can
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_board_control.py ${_e2e_bins}
          --can vcan0
  LABELS can TIMEOUT 180)
# The held-out failure classes of the default filter (issue 9) from the simulated board's
# firmware through `ahrs replay` at 200 Hz, each with a filter that must fail it (about 1 s each):
# fast rotation with rest breaks and a gyro scale error (heading back within 1 deg 15 s into
# each rest; `gyro` alone fails), a magnet carried for 60 s while turning (heading within 3 deg;
# `paper` and `mekf` without its azimuth check fail), taps (tilt 1.5, heading 2 deg).
foreach(_scenario fast-rotation carried-magnet tapping)
  string(REPLACE "-" "_" _name "${_scenario}")
  ahrs_add_script_test(e2e_sim_${_name}
    COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_failure_classes.py ${_e2e_bins}
            --scenario ${_scenario}
    LABELS integration TIMEOUT 300)
endforeach()
# A level turn for 20 min at 100 Hz (the soak's scenario: gyro bias random walk, no rest):
# heading RMSE <= 1.5 deg, largest error <= 3 deg; with BROAD's bias walk it must fail
# (the 1 h soak's CAN leg found the drift). About 15 s.
ahrs_add_script_test(e2e_sim_long_turn
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_long_turn.py ${_e2e_bins}
  LABELS integration TIMEOUT 300)
# Board -> pty -> corrupting relay (seeded, logged faults in 5 % of frames) -> pty -> ahrs run:
# no faulted frame accepted, every fault counted, attitude as e2e_serial_checked.
ahrs_add_script_test(e2e_serial_corrupted
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_serial_corrupted.py ${_e2e_bins}
          --duration 40
  LABELS integration TIMEOUT 180)
# Board -> vcan0 -> ahrs run; candump capture -> ahrs replay; canplayer -> vcan0 -> ahrs run.
ahrs_add_script_test(e2e_can_live_replay_player
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_can_e2e.py ${_e2e_bins} --duration 30
  LABELS can TIMEOUT 240)

# python-can reads the board's frames from vcan0; canmatrix decodes them with common/dbc/ahrs.dbc;
# the values must equal our decoder's (can_decode_log).
ahrs_add_script_test(e2e_can_independent_clients
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_can_independent.py
          --board $<TARGET_FILE:ahrs-board-sim> --decoder $<TARGET_FILE:can_decode_log>
          --duration 5
  LABELS can TIMEOUT 180)

# Faults on a live CAN link: vcan0 down/up, foreign traffic, the board killed and restarted.
ahrs_add_script_test(e2e_can_faults
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_can_faults.py ${_e2e_bins}
  LABELS can TIMEOUT 240)

# --- The live page (--http) in a real browser ---------------------------------------------------
# Debian's chromium, headless, over the DevTools protocol on a pipe, against `ahrs replay
# --realtime --http` of a committed 25 s log; the screenshot and the page's DOM are kept in
# live-page-artefacts/ of the build tree (label browser).
ahrs_add_script_test(live_page_in_chromium
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/web/test_live_page.py
          --ahrs $<TARGET_FILE:ahrs> --log ${PROJECT_SOURCE_DIR}/tests/data/web/cart_25s.raw.gz
          --calibration ${PROJECT_SOURCE_DIR}/tests/data/cross/board.toml
          --artefacts ${CMAKE_BINARY_DIR}/live-page-artefacts
  LABELS "integration;browser" TIMEOUT 120)
