# Tests mirror the tree. Every test is registered with CTest through ahrs_add_gtest().
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# ahrs_add_gtest(NAME SOURCES a.cpp... LIBS lib... [LABELS l...] [TIMEOUT s])
# Labels in use: unit, slow, package (Debian packages: scripts/package), cross (cross trees
# against the native one), can (needs a SocketCAN vcan0; run inside UML where the kernel has no
# CAN), integration, bench.
function(ahrs_add_gtest name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock ahrs_warnings)
  target_compile_definitions(${name} PRIVATE AHRS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

# ahrs_add_benchmark(NAME SOURCES a.cpp... LIBS lib...): Google Benchmark executable, not a CTest
# test (speed is measured, not asserted). scripts/bench runs them.
function(ahrs_add_benchmark name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark ahrs_warnings)
  target_compile_definitions(${name} PRIVATE AHRS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(common)
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(host)
add_subdirectory(integration)
add_subdirectory(cross)      # the same results on every architecture (cross trees)
add_subdirectory(packaging)  # man page, completion, Debian packages
add_subdirectory(fuzz)
add_subdirectory(bench)
add_subdirectory(lint)
