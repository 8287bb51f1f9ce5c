# firmware_executable(NAME
#                     SOURCES file...          sources compiled into the image (start-up code and
#                                              syscalls belong here, not in a library: see
#                                              firmware/board/stm32f405/syscalls.cpp)
#                     LINKER_SCRIPT file
#                     [LIBS target...]
#                     [FLASH_TARGET name]      default "flash"
#                     [NO_FLASH_TARGET])       no flash target (test images)
#
# Builds NAME.elf and, on every build, next to it:
#   NAME.map        linker map (cross reference included)
#   NAME.bin        raw image for 0x08000000 (st-flash, stm32flash)
#   NAME.hex        Intel HEX (carries its own addresses)
#   NAME.size.txt   size report: flash and RAM per region with the limits of the part
# and prints the linker's --print-memory-usage table and the size report.
# The FLASH_TARGET writes the image through an ST-Link with OpenOCD:
#   openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c "program NAME.elf verify reset exit"
include_guard(GLOBAL)
include(${CMAKE_CURRENT_LIST_DIR}/firmware-flags.cmake)

set(AHRS_FW_SIZE_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/firmware-size.cmake)
set(AHRS_OPENOCD_INTERFACE "interface/stlink.cfg" CACHE STRING "OpenOCD interface config")
set(AHRS_OPENOCD_TARGET "target/stm32f4x.cfg" CACHE STRING "OpenOCD target config")

function(firmware_executable name)
  cmake_parse_arguments(FW "NO_FLASH_TARGET" "LINKER_SCRIPT;FLASH_TARGET" "SOURCES;LIBS" ${ARGN})
  if(NOT FW_LINKER_SCRIPT)
    message(FATAL_ERROR "firmware_executable(${name}): LINKER_SCRIPT is required")
  endif()
  if(FW_NO_FLASH_TARGET)
    set(FW_FLASH_TARGET "")
  elseif(NOT FW_FLASH_TARGET)
    set(FW_FLASH_TARGET flash)
  endif()

  add_executable(${name} ${FW_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${FW_LINKER_SCRIPT})
  target_link_libraries(${name} PRIVATE ${FW_LIBS})
  set(_out $<TARGET_FILE_DIR:${name}>/${name})
  target_link_options(${name} PRIVATE ${AHRS_FW_LINK_FLAGS} -T${FW_LINKER_SCRIPT} -Wl,-Map=${_out}.map,--cref
                      -Wl,--print-memory-usage)

  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:${name}> ${_out}.bin
    COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:${name}> ${_out}.hex
    COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:${name}> -DSIZE_TOOL=${CMAKE_SIZE}
            -DOUT=${_out}.size.txt -P ${AHRS_FW_SIZE_SCRIPT}
    COMMENT "${name}: .bin, .hex, size report"
    VERBATIM)

  if(FW_FLASH_TARGET)
    find_program(AHRS_OPENOCD openocd)
    add_custom_target(${FW_FLASH_TARGET}
      COMMAND ${AHRS_OPENOCD} -f ${AHRS_OPENOCD_INTERFACE} -f ${AHRS_OPENOCD_TARGET}
              -c "program $<TARGET_FILE:${name}> verify reset exit"
      DEPENDS ${name}
      COMMENT "Flashing ${name}.elf through the ST-Link (OpenOCD)"
      USES_TERMINAL VERBATIM)
  endif()
endfunction()
