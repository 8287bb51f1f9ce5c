# libFuzzer targets (clang only): configure with the host-fuzz preset (AHRS_FUZZ=ON), build
# `fuzz_all`, run with scripts/fuzz BUILD_DIR SECONDS. Seed corpora live in corpus/<target>/,
# dictionaries in dict/<target>.dict; docs/fuzzing.md has the targets and their results.
option(AHRS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(NOT AHRS_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AHRS_FUZZ needs clang (use the host-fuzz preset)")
endif()

set(_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined
                -fno-omit-frame-pointer)
# This build tree holds the fuzzers only: the libraries they test are compiled here with the
# sanitizers and libFuzzer's coverage instrumentation (fuzzer-no-link), and toml++ is compiled
# into them from its headers instead of linking Debian's shared library, so that the TOML parser
# is instrumented too.
set(_fuzzed_libs ahrs_common ahrs_hal_linux ahrs_estimator ahrs_cal ahrs_eval ahrs_io ahrs_sim
                 ahrs_fw_app ahrs_fw_drivers ahrs_board_sim)
foreach(_lib ${_fuzzed_libs})
  target_compile_options(${_lib} PRIVATE -fsanitize=fuzzer-no-link ${_sanitizers})
endforeach()
# -fno-sanitize=unreachable in the TOML-using libraries only: toml++ 3.3.0 (Debian 12) reaches
# a TOML_UNREACHABLE in is_non_ascii_horizontal_whitespace() for some non-ASCII characters
# (upstream issues #190 and #295, fixed after 3.3.0). Found by fuzz_config_toml and
# fuzz_scenario_toml; their inputs are in the seed corpora (toml_unreachable_*), and every other
# check still runs on them. docs/fuzzing.md ("Findings") has what the release build does.
foreach(_lib ahrs_cal ahrs_io ahrs_board_sim)
  target_compile_options(${_lib} PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/toml_header_only.h
                                         -fno-sanitize=unreachable)
endforeach()

add_custom_target(fuzz_all)
# ahrs_add_fuzzer(NAME LIBS lib...): NAME.cpp linked with libFuzzer and the sanitizers.
function(ahrs_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${_sanitizers})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${_sanitizers})
  target_link_libraries(${name} PRIVATE ${F_LIBS} ahrs_warnings)
  add_dependencies(fuzz_all ${name})
  set_property(GLOBAL APPEND PROPERTY AHRS_FUZZERS ${name})
endfunction()

# Wire decoders (common/).
ahrs_add_fuzzer(fuzz_gpadc LIBS ahrs_common)
ahrs_add_fuzzer(fuzz_can_reassembler LIBS ahrs_common)
ahrs_add_fuzzer(fuzz_command LIBS ahrs_common)
ahrs_add_fuzzer(fuzz_command_can LIBS ahrs_common)
# Files a user hands in.
ahrs_add_fuzzer(fuzz_candump_log LIBS ahrs_io)
ahrs_add_fuzzer(fuzz_raw_log LIBS ahrs_io)
ahrs_add_fuzzer(fuzz_log_file LIBS ahrs_io)
ahrs_add_fuzzer(fuzz_imu_csv LIBS ahrs_eval)
ahrs_add_fuzzer(fuzz_code_csv LIBS ahrs_cal)
ahrs_add_fuzzer(fuzz_calibration_toml LIBS ahrs_cal)
ahrs_add_fuzzer(fuzz_config_toml LIBS ahrs_io)
ahrs_add_fuzzer(fuzz_scenario_toml LIBS ahrs_board_sim)

# The list scripts/fuzz runs.
get_property(_fuzzers GLOBAL PROPERTY AHRS_FUZZERS)
list(JOIN _fuzzers "\n" _fuzzer_lines)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fuzz_targets.txt "${_fuzzer_lines}\n")
