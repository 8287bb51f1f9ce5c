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
