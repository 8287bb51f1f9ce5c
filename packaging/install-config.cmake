# Install-time part of host.cmake (install(SCRIPT)): the files whose content or place depends on
# the prefix that is installed to, known only now (`cmake --install --prefix P`, or /usr in a
# package): the systemd unit names P/bin/ahrs and the configuration, and the configuration goes to
# /etc for the prefix /usr (as GNUInstallDirs does), else to P/etc. AHRS_PACKAGING_SRC and
# AHRS_PACKAGING_BIN are set by host.cmake.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_etc /etc)
else()
  set(_etc ${CMAKE_INSTALL_PREFIX}/etc)
endif()
set(AHRS_UNIT_BINDIR ${CMAKE_INSTALL_PREFIX}/bin)
set(AHRS_UNIT_SYSCONFDIR ${_etc})
set(AHRS_UNIT_DOCDIR ${CMAKE_INSTALL_PREFIX}/share/doc/ahrs)
configure_file(${AHRS_PACKAGING_SRC}/systemd/ahrs.service.in
               ${AHRS_PACKAGING_BIN}/installed/ahrs.service @ONLY)
file(INSTALL ${AHRS_PACKAGING_BIN}/installed/ahrs.service
     DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
file(INSTALL ${AHRS_PACKAGING_SRC}/systemd/ahrs.toml DESTINATION ${_etc}/ahrs)
