# Read by cpack at packaging time (CPACK_PROJECT_CONFIG_FILE). dpkg-shlibdeps, run by cpack for
# the runtime dependencies, works for the architecture in DEB_HOST_ARCH and reads the binary with
# that architecture's objdump: for the cross trees, the target's.
if(CPACK_AHRS_DEB_ARCH)
  execute_process(COMMAND dpkg-architecture -a${CPACK_AHRS_DEB_ARCH} -qDEB_HOST_GNU_TYPE
                  OUTPUT_VARIABLE _gnu_type OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  set(ENV{DEB_HOST_ARCH} ${CPACK_AHRS_DEB_ARCH})
  if(_gnu_type)
    set(ENV{DEB_HOST_GNU_TYPE} ${_gnu_type})
    find_program(_objdump ${_gnu_type}-objdump)
    if(_objdump)
      set(ENV{OBJDUMP} ${_objdump})
    endif()
  endif()
endif()
