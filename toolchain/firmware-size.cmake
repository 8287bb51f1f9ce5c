# Size report of a firmware ELF: cmake -DELF=x.elf -DSIZE_TOOL=arm-none-eabi-size -DOUT=x.size.txt
#   -P firmware-size.cmake
# Sums the sections of `size -A` per memory: flash (what is programmed: vectors, code, constants,
# initialisers of .data), SRAM (.data, .bss, .noinit), the reserved main stack, and CCM (.ccm).
foreach(v ELF SIZE_TOOL OUT)
  if(NOT ${v})
    message(FATAL_ERROR "firmware-size.cmake: ${v} not set")
  endif()
endforeach()
execute_process(COMMAND ${SIZE_TOOL} -A -d ${ELF} OUTPUT_VARIABLE _sections RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "${SIZE_TOOL} failed on ${ELF}")
endif()
set(flash 0)
set(sram 0)
set(ccm 0)
set(stack 0)
string(REPLACE "\n" ";" _lines "${_sections}")
foreach(line IN LISTS _lines)
  if(line MATCHES "^(\\.[A-Za-z0-9_.]+)[ \t]+([0-9]+)[ \t]+([0-9]+)")
    set(sec ${CMAKE_MATCH_1})
    set(sz ${CMAKE_MATCH_2})
    set(addr ${CMAKE_MATCH_3})
    if(sec STREQUAL ".stack")
      set(stack ${sz})
    elseif(addr GREATER_EQUAL 134217728 AND addr LESS 135266304)        # 0x08000000 + 1 MiB
      math(EXPR flash "${flash} + ${sz}")
    elseif(addr GREATER_EQUAL 536870912 AND addr LESS 537001984)    # 0x20000000 + 128 KiB
      math(EXPR sram "${sram} + ${sz}")
      if(sec STREQUAL ".data")
        math(EXPR flash "${flash} + ${sz}")                         # its initialisers
      endif()
    elseif(addr GREATER_EQUAL 268435456 AND addr LESS 268500992)    # 0x10000000 + 64 KiB
      math(EXPR ccm "${ccm} + ${sz}")
    endif()
  endif()
endforeach()
math(EXPR ram_total "${sram} + ${ccm} + ${stack}")
get_filename_component(_name ${ELF} NAME)
set(report "${_name} size report (STM32F405: 1024 KiB flash, 128 KiB SRAM, 64 KiB CCM)
  flash          ${flash} bytes  (vectors, code, constants, .data initialisers)
  SRAM           ${sram} bytes  (.data + .bss + .noinit)
  main stack     ${stack} bytes  (reserved, bottom of SRAM)
  CCM data       ${ccm} bytes
  RAM total      ${ram_total} bytes  (SRAM + stack + CCM)
sections (size -A):
${_sections}")
file(WRITE ${OUT} "${report}")
message(STATUS "${report}")
