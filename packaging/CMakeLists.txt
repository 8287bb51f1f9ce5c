# Debian packages, made with `cpack -G DEB` from the build trees that the tests ran on:
#   host trees (host-release, host-arm64, host-armhf)   ahrs_<version>_<arch>.deb
#   the firmware tree (fw-release)                      ahrs-firmware_<version>_all.deb
#   cd build/host-release && cpack        (or: cpack --config build/<tree>/CPackConfig.cmake)
#
# Why cpack and not debian/ + dpkg-buildpackage: a package per architecture is made from the tree
# that was built and tested once (CI time: dpkg-buildpackage would build each architecture again,
# and a cross dpkg-buildpackage needs every build dependency resolved for the target by apt), the
# firmware package comes from the bare-metal tree without a second source package, and the
# repository keeps its fixed top level (no debian/). What debhelper would generate is written here
# and checked by lintian (tests/packaging): maintainer scripts, conffiles, compressed man pages and
# changelog, copyright. dpkg-shlibdeps still computes the runtime dependencies.
# The version is the project's (CMakeLists.txt), native (no Debian revision).
set(AHRS_DEB_MAINTAINER "Strapdown AHRS developers <ahrs-dev@lists.invalid>"
    CACHE STRING "Maintainer field of the Debian packages")
set(AHRS_DEB_HOMEPAGE "" CACHE STRING "Homepage field of the Debian packages (empty: none)")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT ${AHRS_DEB_MAINTAINER})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
if(AHRS_DEB_HOMEPAGE)
  set(CPACK_DEBIAN_PACKAGE_HOMEPAGE ${AHRS_DEB_HOMEPAGE})
endif()
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/packages)

# changelog.gz and copyright of one package, as Debian wants them in /usr/share/doc/<package>.
function(ahrs_deb_doc_files package component)
  set(_gz ${CMAKE_CURRENT_BINARY_DIR}/${package}/changelog.gz)
  add_custom_command(OUTPUT ${_gz}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/${package}
    COMMAND gzip -9nc ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog > ${_gz}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog VERBATIM)
  add_custom_target(${package}_changelog ALL DEPENDS ${_gz})
  install(FILES ${_gz} ${CMAKE_CURRENT_SOURCE_DIR}/debian/copyright
          DESTINATION share/doc/${package} COMPONENT ${component})
endfunction()

# A man page, gzipped at build time (Debian installs them compressed).
function(ahrs_man_page page component)
  get_filename_component(_name ${page} NAME)
  set(_gz ${CMAKE_CURRENT_BINARY_DIR}/man/${_name}.gz)
  add_custom_command(OUTPUT ${_gz}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
    COMMAND gzip -9nc ${page} > ${_gz}
    DEPENDS ${page} VERBATIM)
  add_custom_target(man_${_name} ALL DEPENDS ${_gz})
  install(FILES ${_gz} DESTINATION share/man/man1 COMPONENT ${component})
endfunction()

if(AHRS_TARGET_FIRMWARE)
  include(firmware.cmake)
else()
  include(host.cmake)
endif()
include(CPack)
