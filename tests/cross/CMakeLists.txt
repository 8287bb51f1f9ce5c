# The same results on every architecture (presets host-arm64, host-armhf under qemu-user):
# a cross tree compares its programs with those of the native tree (AHRS_NATIVE_BUILD_DIR) over
# the committed replay tests/data/cross/cart_50hz.raw.gz. compare_archs.py states the tolerance.
find_package(ZLIB REQUIRED)
add_executable(cross_dump cross_dump.cpp)
target_link_libraries(cross_dump PRIVATE ahrs_common ZLIB::ZLIB ahrs_warnings)

if(CMAKE_CROSSCOMPILING)
  set(AHRS_NATIVE_BUILD_DIR ${PROJECT_SOURCE_DIR}/build/host-release CACHE PATH
      "Native build tree whose programs are the reference of the cross-architecture tests")
  set(_data ${PROJECT_SOURCE_DIR}/tests/data/cross)
  set(_cmp ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare_archs.py)
  add_test(NAME cross_integer_identical
    COMMAND ${_cmp} integer --native ${AHRS_NATIVE_BUILD_DIR}/tests/cross/cross_dump
            --target $<TARGET_FILE:cross_dump> --emulator ${CMAKE_CROSSCOMPILING_EMULATOR}
            --log ${_data}/cart_50hz.raw.gz)
  add_test(NAME cross_replay_within_tolerance
    COMMAND ${_cmp} replay --native ${AHRS_NATIVE_BUILD_DIR}/host/app/ahrs
            --target $<TARGET_FILE:ahrs> --emulator ${CMAKE_CROSSCOMPILING_EMULATOR}
            --log ${_data}/cart_50hz.raw.gz --calibration ${_data}/board.toml)
  set_tests_properties(cross_integer_identical cross_replay_within_tolerance PROPERTIES
                       LABELS "cross" TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
