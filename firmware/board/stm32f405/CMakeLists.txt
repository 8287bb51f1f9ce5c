# The STM32F405 image: start-up code, vector table, linker script and the wiring of the
# register-level backends (hal/stm32f4) to the firmware app. Built by the fw-release preset:
#   cmake --preset fw-release && cmake --build --preset fw-release
#   -> build/fw-release/firmware/board/stm32f405/ahrs-fw.{elf,bin,hex,map,size.txt}
#   cmake --build --preset fw-release --target flash     (ST-Link + OpenOCD)
include(${PROJECT_SOURCE_DIR}/toolchain/firmware.cmake)

set(AHRS_FW_BAUD 115200 CACHE STRING "USART2 baud rate of the image (115200, 460800, 921600)")
set(AHRS_FW_SAMPLE_RATE_HZ 100 CACHE STRING "Sample rate of the image, 1..1000 Hz")
set(AHRS_FW_UART_FORM 0 CACHE STRING "UART frame form: 0 checked, 1 paper")
set(AHRS_FW_CAN 1 CACHE STRING "1: send on CAN1 when a controller and bus answer at start-up")

# The build id INFO reports (docs/protocol.md): the commit the tree was configured at, 8 hex
# digits (0 outside a git checkout; reconfigure to refresh it).
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} rev-parse --short=8 HEAD
                OUTPUT_VARIABLE _ahrs_rev OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                RESULT_VARIABLE _ahrs_rev_rc)
if(NOT _ahrs_rev_rc EQUAL 0 OR NOT _ahrs_rev MATCHES "^[0-9a-f]+$")
  set(_ahrs_rev 0)
endif()
set(AHRS_FW_BUILD_ID 0x${_ahrs_rev}U)

# The start-up code and the syscalls are sources of the image, not a library: syscalls.cpp's
# _sbrk must be linked before libnosys' to forbid the heap.
set(AHRS_FW_BOARD_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/startup.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/syscalls.cpp
    CACHE INTERNAL "")
set(AHRS_FW_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld CACHE INTERNAL "")
set_source_files_properties(syscalls.cpp PROPERTIES COMPILE_OPTIONS "${AHRS_FW_SYSCALLS_FLAGS}")

# One image of the board from these sources: the real one, or a test image with one extra define.
function(ahrs_board_image name)
  cmake_parse_arguments(IMG "NO_FLASH_TARGET" "UART_FORM;RATE;BAUD" "DEFINES;SOURCES" ${ARGN})
  foreach(setting UART_FORM RATE BAUD)
    if(NOT DEFINED IMG_${setting})
      set(_default ${AHRS_FW_${setting}})
      if(setting STREQUAL "RATE")
        set(_default ${AHRS_FW_SAMPLE_RATE_HZ})
      endif()
      set(IMG_${setting} ${_default})
    endif()
  endforeach()
  set(_no_flash "")
  if(IMG_NO_FLASH_TARGET)
    set(_no_flash NO_FLASH_TARGET)
  endif()
  firmware_executable(${name}
    SOURCES main.cpp board.cpp ${AHRS_FW_BOARD_SOURCES} ${IMG_SOURCES}
    LINKER_SCRIPT ${AHRS_FW_LINKER_SCRIPT}
    LIBS ahrs_fw_app ahrs_hal_stm32f4 ahrs_warnings
    ${_no_flash})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE AHRS_FW_BAUD=${IMG_BAUD}
                             AHRS_FW_SAMPLE_RATE_HZ=${IMG_RATE}
                             AHRS_FW_UART_FORM=${IMG_UART_FORM} AHRS_FW_CAN=${AHRS_FW_CAN}
                             AHRS_FW_BUILD_ID=${AHRS_FW_BUILD_ID} ${IMG_DEFINES})
endfunction()

ahrs_board_image(ahrs-fw)

# Test images for the QEMU tests (tests/firmware/board/stm32f405, test_hooks.hpp): the same sources with one
# define each, never to be flashed to a board (no flash target).
#   ahrs-fw-faulttest      on its first boot, an undefined instruction after 3 s of uptime
#   ahrs-fw-stacktest      on its first boot, a recursion without bound after 2 s
#   ahrs-fw-clockfallback  the crystal path fails: HSI PLL at 168 MHz, the longest banner line
ahrs_board_image(ahrs-fw-faulttest NO_FLASH_TARGET DEFINES AHRS_FW_TEST_FAULT_AFTER_MS=3000)
ahrs_board_image(ahrs-fw-stacktest NO_FLASH_TARGET DEFINES AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS=2000)
ahrs_board_image(ahrs-fw-clockfallback NO_FLASH_TARGET DEFINES AHRS_FW_TEST_CLOCK_FALLBACK=1)

# The QEMU board variant (tests/firmware/board/stm32f405/qemu_adc.py): the ADC codes come from a host file
# through semihosting behind the SPI interface; the app, the driver and the encoder are the real
# ones. One image per UART form, both at the highest rate (1 kHz, 921600 baud), and the
# calibration digest over all codes.
set(_qemu_variant SOURCES qemu_variant.cpp semihosted_adc.cpp)
ahrs_board_image(ahrs-fw-qemu-checked NO_FLASH_TARGET RATE 1000 BAUD 921600 ${_qemu_variant}
                 DEFINES AHRS_FW_QEMU_ADC=1)
ahrs_board_image(ahrs-fw-qemu-paper NO_FLASH_TARGET UART_FORM 1 RATE 1000 BAUD 921600
                 ${_qemu_variant} DEFINES AHRS_FW_QEMU_ADC=1)
# ... and the variant that stores a calibration after 300 ms, its erase stalling 400 ms.
ahrs_board_image(ahrs-fw-qemu-erase NO_FLASH_TARGET RATE 1000 BAUD 921600 ${_qemu_variant}
                 DEFINES AHRS_FW_QEMU_ADC=1 AHRS_FW_TEST_ERASE_AT_MS=300
                 AHRS_FW_TEST_ERASE_STALL_MS=400)
ahrs_board_image(ahrs-fw-caldigest NO_FLASH_TARGET ${_qemu_variant}
                 DEFINES AHRS_FW_TEST_CAL_DIGEST=1)
