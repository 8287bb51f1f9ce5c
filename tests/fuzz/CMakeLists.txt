# libFuzzer targets (clang only): configure with the host-fuzz preset (AHRS_FUZZ=ON), build
# `fuzz_all`, run with scripts/fuzz BUILD_DIR SECONDS. Seed corpora live in corpus/<target>/.
option(AHRS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(NOT AHRS_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AHRS_FUZZ needs clang (use the host-fuzz preset)")
endif()

set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                -fno-omit-frame-pointer)
add_custom_target(fuzz_all)
foreach(_t fuzz_gpadc fuzz_can_reassembler)
  # The library under test is compiled again with the sanitizers and coverage instrumentation.
  add_executable(${_t} ${_t}.cpp ${PROJECT_SOURCE_DIR}/common/src/gpadc.cpp
                        ${PROJECT_SOURCE_DIR}/common/src/board_status.cpp
                        ${PROJECT_SOURCE_DIR}/common/src/can_layout.cpp)
  target_include_directories(${_t} PRIVATE ${PROJECT_SOURCE_DIR}/common/include)
  target_compile_options(${_t} PRIVATE ${_fuzz_flags})
  target_link_options(${_t} PRIVATE ${_fuzz_flags})
  target_link_libraries(${_t} PRIVATE ahrs_warnings)
  add_dependencies(fuzz_all ${_t})
endforeach()
