# The man page and the bash completion against the program's own --help (label `unit`), and the
# Debian packages (label `package`: cpack, lintian, systemd-analyze verify, an install into a
# scratch root with dpkg --root): `ctest -L package` in a tree (scripts/test, scripts/cross);
# they need `scripts/setup --package` (lintian).
set(_pkg ${PROJECT_SOURCE_DIR}/packaging)
add_test(NAME man_page_matches_help
  COMMAND ${AHRS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_man_page.py --ahrs $<TARGET_FILE:ahrs>
          --man ${_pkg}/man/ahrs.1)
add_test(NAME bash_completion_matches_help
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_completion.sh $<TARGET_FILE:ahrs>
          ${_pkg}/completion/ahrs)
add_test(NAME ahrs_flash_routes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ahrs_flash.sh ${_pkg}/ahrs-flash
          ${_pkg}/man/ahrs-flash.1)
set_tests_properties(man_page_matches_help bash_completion_matches_help ahrs_flash_routes
                     PROPERTIES LABELS "unit;packaging" TIMEOUT 120)

# The packages: cpack in this tree (and, from the native tree, in the firmware tree), then each
# package checked and installed into a scratch root (test_package.sh).
add_test(NAME package_make_ahrs
  COMMAND ${CMAKE_CPACK_COMMAND} --config ${CMAKE_BINARY_DIR}/CPackConfig.cmake
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(package_make_ahrs PROPERTIES FIXTURES_SETUP deb_ahrs)
add_test(NAME package_ahrs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ahrs ${CMAKE_BINARY_DIR}/packages
          ${PROJECT_VERSION})
set_tests_properties(package_ahrs PROPERTIES FIXTURES_REQUIRED deb_ahrs)
set(_package_tests package_make_ahrs package_ahrs)
if(NOT CMAKE_CROSSCOMPILING)
  set(AHRS_FIRMWARE_BUILD_DIR ${PROJECT_SOURCE_DIR}/build/fw-release CACHE PATH
      "Firmware build tree (preset fw-release) that the ahrs-firmware package is made from")
  add_test(NAME package_make_firmware
    COMMAND ${CMAKE_CPACK_COMMAND} --config ${AHRS_FIRMWARE_BUILD_DIR}/CPackConfig.cmake
    WORKING_DIRECTORY ${AHRS_FIRMWARE_BUILD_DIR})
  set_tests_properties(package_make_firmware PROPERTIES FIXTURES_SETUP deb_firmware)
  add_test(NAME package_ahrs_firmware
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ahrs-firmware
            ${AHRS_FIRMWARE_BUILD_DIR}/packages ${PROJECT_VERSION})
  set_tests_properties(package_ahrs_firmware PROPERTIES FIXTURES_REQUIRED deb_firmware)
  list(APPEND _package_tests package_make_firmware package_ahrs_firmware)
endif()
set_tests_properties(${_package_tests} PROPERTIES LABELS package TIMEOUT 300 RUN_SERIAL ON)
