# clang-format check (root .clang-format) through scripts/lint, over every C/C++ file of ours.
find_program(AHRS_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(NOT AHRS_CLANG_FORMAT)
  message(FATAL_ERROR "clang-format not found (scripts/setup installs it)")
endif()
set(AHRS_LINT_FORMAT_DIRS common hal firmware host tests)
add_test(NAME lint_format
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/lint --format-only ${AHRS_LINT_FORMAT_DIRS}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(lint_format PROPERTIES LABELS "unit;lint" TIMEOUT 120
                     ENVIRONMENT "CLANG_FORMAT=${AHRS_CLANG_FORMAT}")

# Every command example in the README, docs/*.md and the --help footers: our programs' command
# lines parsed and checked with AHRS_CHECK_ARGS (nothing runs), scripts, presets and targets that
# exist (tests/lint/check_doc_commands.py). About 2 s.
add_test(NAME docs_command_examples
         COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_commands.py
                 --root ${PROJECT_SOURCE_DIR} --ahrs $<TARGET_FILE:ahrs>
                 --board-sim $<TARGET_FILE:ahrs-board-sim>)
set_tests_properties(docs_command_examples PROPERTIES LABELS "unit;lint" TIMEOUT 120)
