# Proves that the firmware link forbids the heap:
#   cmake -DSOURCE_DIR=<project root> -DCXX=arm-none-eabi-g++ -DWORK_DIR=<dir> -P heap_forbidden.cmake
# Compiles the board's start-up code and syscalls (firmware/board/stm32f405) with the image's own
# flags (toolchain/firmware-flags.cmake) and links heap_probe.cpp with the image's linker script:
# the probe without heap use must link (so the command is right), the probes calling malloc and
# operator new must fail, and for the right reason: the undefined ahrs_heap_is_forbidden.
foreach(v SOURCE_DIR CXX WORK_DIR)
  if(NOT ${v})
    message(FATAL_ERROR "heap_forbidden: ${v} not set")
  endif()
endforeach()
if(NOT EXISTS "${CXX}")
  message(FATAL_ERROR "heap_forbidden: cross compiler not found (${CXX}); install "
                      "gcc-arm-none-eabi (scripts/setup)")
endif()
include(${SOURCE_DIR}/toolchain/firmware-flags.cmake)
set(board ${SOURCE_DIR}/firmware/board/stm32f405)
set(flags ${AHRS_FW_MCU_FLAGS} ${AHRS_FW_CXX_FLAGS} ${AHRS_FW_LTO_FLAGS} -std=c++20 -Os -I${board}
          -I${SOURCE_DIR}/hal/stm32f4/include -I${SOURCE_DIR}/hal/include
          -I${SOURCE_DIR}/common/include)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

set(objects "")
foreach(src ${board}/startup.cpp ${board}/syscalls.cpp
            ${SOURCE_DIR}/hal/stm32f4/src/clock_tree.cpp)
  get_filename_component(stem ${src} NAME_WE)
  set(extra "")
  if(stem STREQUAL "syscalls")
    set(extra ${AHRS_FW_SYSCALLS_FLAGS})  # as in the image (firmware-flags.cmake)
  endif()
  execute_process(COMMAND ${CXX} ${flags} ${extra} -c ${src} -o ${WORK_DIR}/${stem}.o
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "heap_forbidden: compiling ${src} failed:\n${err}")
  endif()
  list(APPEND objects ${WORK_DIR}/${stem}.o)
endforeach()

function(link_probe name define result_var log_var)
  set(defs "")
  if(define)
    set(defs -D${define})
  endif()
  execute_process(
    COMMAND ${CXX} ${flags} ${defs} ${CMAKE_CURRENT_LIST_DIR}/heap_probe.cpp ${objects}
            ${AHRS_FW_LINK_FLAGS} -T${board}/stm32f405.ld -o ${WORK_DIR}/${name}.elf
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(${result_var} ${rc} PARENT_SCOPE)
  set(${log_var} "${out}${err}" PARENT_SCOPE)
endfunction()

link_probe(no_heap "" rc log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "heap_forbidden: the probe WITHOUT heap use must link, but failed:\n${log}")
endif()
message(STATUS "probe without heap: links (as it must)")

foreach(kind MALLOC NEW)
  link_probe(probe_${kind} AHRS_PROBE_${kind} rc log)
  if(rc EQUAL 0)
    message(FATAL_ERROR "heap_forbidden: the ${kind} probe LINKED; the heap is not forbidden")
  endif()
  if(NOT log MATCHES "undefined reference to `ahrs_heap_is_forbidden'")
    message(FATAL_ERROR "heap_forbidden: the ${kind} probe failed, but not because of the heap "
                        "guard:\n${log}")
  endif()
  message(STATUS "probe with ${kind}: link fails with `ahrs_heap_is_forbidden' (as it must)")
endforeach()
