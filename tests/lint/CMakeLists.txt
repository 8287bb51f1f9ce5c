# clang-format check (root .clang-format) through scripts/lint. Covers the finished parts only for
# now; the lead widens DIRS to the whole tree once every part has landed.
find_program(AHRS_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(NOT AHRS_CLANG_FORMAT)
  message(WARNING "clang-format not found: test lint_format left out")
  return()
endif()
set(AHRS_LINT_FORMAT_DIRS common hal firmware tests/common tests/firmware tests/fuzz)
add_test(NAME lint_format
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/lint --format-only ${AHRS_LINT_FORMAT_DIRS}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(lint_format PROPERTIES LABELS "unit;lint" TIMEOUT 120
                     ENVIRONMENT "CLANG_FORMAT=${AHRS_CLANG_FORMAT}")
