# The `ahrs` package (and `cmake --install` of a host tree): the program (installed by host/app),
# the systemd unit with its sysusers.d and tmpfiles.d entries, the example configuration in
# /etc/ahrs (a conffile), the man page, bash completion, the plotting script and the docs.
# Runtime dependencies: dpkg-shlibdeps over the program. Suggested: what `ahrs plot` runs.

# Debian architecture of this tree: the target's multiarch triplet (cross toolchains set it; a
# native build detects it), else what dpkg says.
set(_deb_arch_of_x86_64-linux-gnu amd64)
set(_deb_arch_of_aarch64-linux-gnu arm64)
set(_deb_arch_of_arm-linux-gnueabihf armhf)
set(AHRS_DEB_ARCH "${_deb_arch_of_${CMAKE_LIBRARY_ARCHITECTURE}}")
if(NOT AHRS_DEB_ARCH)
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE AHRS_DEB_ARCH
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()

set(_sys ${CMAKE_CURRENT_SOURCE_DIR}/systemd)
install(CODE "set(AHRS_PACKAGING_SRC \"${CMAKE_CURRENT_SOURCE_DIR}\")
              set(AHRS_PACKAGING_BIN \"${CMAKE_CURRENT_BINARY_DIR}\")" COMPONENT ahrs)
install(SCRIPT install-config.cmake COMPONENT ahrs)  # the unit and /etc/ahrs/ahrs.toml
install(FILES ${_sys}/ahrs.sysusers DESTINATION lib/sysusers.d RENAME ahrs.conf COMPONENT ahrs)
install(FILES ${_sys}/ahrs.tmpfiles DESTINATION lib/tmpfiles.d RENAME ahrs.conf COMPONENT ahrs)
install(FILES completion/ahrs DESTINATION share/bash-completion/completions COMPONENT ahrs)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_attitude.py DESTINATION share/ahrs
        COMPONENT ahrs)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/host.md
              ${PROJECT_SOURCE_DIR}/docs/operations.md ${PROJECT_SOURCE_DIR}/docs/calibration.md
              ${PROJECT_SOURCE_DIR}/docs/protocol.md ${PROJECT_SOURCE_DIR}/docs/estimator.md
        DESTINATION share/doc/ahrs COMPONENT ahrs)
ahrs_man_page(${CMAKE_CURRENT_SOURCE_DIR}/man/ahrs.1 ahrs)
ahrs_deb_doc_files(ahrs ahrs)

set(CPACK_COMPONENTS_ALL ahrs)
set(CPACK_DEBIAN_AHRS_PACKAGE_NAME ahrs)
set(CPACK_DEBIAN_AHRS_PACKAGE_ARCHITECTURE ${AHRS_DEB_ARCH})
set(CPACK_DEBIAN_AHRS_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_AHRS_PACKAGE_SUGGESTS "python3, python3-matplotlib, python3-numpy")
# --http serves Debian's three.js from its installed path (found at run time).
set(CPACK_DEBIAN_AHRS_PACKAGE_RECOMMENDS "libjs-three")
# One package per tree: the summary (first line of Description) is the package's own.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "strapdown attitude and heading reference system, host program")
set(CPACK_COMPONENT_AHRS_DESCRIPTION
    "The host side of a strapdown AHRS for small unmanned helicopters: reads the\n"
    "sensor board over a serial port or SocketCAN, calibrates its ADC codes in\n"
    "fixed point, fuses them with a quaternion Kalman filter and hands attitude to\n"
    "the flight software as CSV, JSON lines or UDP datagrams. Also records raw\n"
    "frames, replays logs, runs filters over IMU files and calibrates boards.\n"
    "A systemd unit runs it as the unprivileged user ahrs.")
string(JOIN "" CPACK_COMPONENT_AHRS_DESCRIPTION ${CPACK_COMPONENT_AHRS_DESCRIPTION})
set(_control ${CMAKE_CURRENT_SOURCE_DIR}/debian/ahrs)
set(CPACK_DEBIAN_AHRS_PACKAGE_CONTROL_EXTRA
    ${_control}/conffiles ${_control}/postinst ${_control}/prerm ${_control}/postrm)
# dpkg-shlibdeps reads the target's libraries: tell it the architecture (it runs in cpack).
set(CPACK_AHRS_DEB_ARCH ${AHRS_DEB_ARCH})
set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_SOURCE_DIR}/cpack-project.cmake)
set(CPACK_STRIP_FILES ON)
# The configuration goes to /etc, outside the prefix: install into DESTDIR with the prefix /usr.
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
