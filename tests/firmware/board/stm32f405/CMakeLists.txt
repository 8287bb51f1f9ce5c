# Tests of the cross-built STM32F405 image, run from the host build:
#   stm32_heap_forbidden  links probes with the firmware's flags, start-up code and linker script:
#                         malloc / operator new must fail on ahrs_heap_is_forbidden, no-heap links
#   stm32_image           the real image: exists with .bin/.hex/.map/size report, vector table,
#                         no heap symbols, flash <= 32 KiB and RAM <= 8 KiB
#   stm32_qemu_boot       boots the real image in QEMU (netduinoplus2) for a few seconds: status
#                         sentences with clock_fallback=1 and spi_faults counting, no hang, no reset
#   stm32_qemu_clock_fallback  boots ahrs-fw-clockfallback (AHRS_FW_TEST_CLOCK_FALLBACK: the
#                         crystal path fails, the board runs on the HSI PLL at 168 MHz): the banner
#                         prints its longest line complete, and the status sentences keep coming
#   stm32_qemu_stack_overflow  boots ahrs-fw-stacktest (AHRS_FW_TEST_STACK_OVERFLOW_AFTER_MS): it
#                         recurses without bound into the MPU guard region at the bottom of the
#                         stack; the fault handler (on its own stack) records it and resets, the
#                         second boot reports the overflow and runs on
#   stm32_qemu_rx         the receive line: bytes written to QEMU's -serial stdio reach the app of
#                         the real image (uart_rx_bytes in the status); every byte accounted for
#   stm32_qemu_command    the command channel: INFO, STATUS, RATE, a replay and a bad checksum
#                         sent on -serial stdio; every reply checked, the new rate in the status
#   stm32_qemu_fault      boots ahrs-fw-faulttest (the same sources with AHRS_FW_TEST_FAULT_AFTER_MS):
#                         it hits an undefined instruction, the fault handler records it and
#                         resets, the second boot reports exactly that fault and runs on
# The image comes from the fw-release preset (scripts/test builds it first). A missing image, cross
# compiler or QEMU FAILS these tests with a message saying what to build or install.
set(AHRS_FIRMWARE_IMAGE
    ${PROJECT_SOURCE_DIR}/build/fw-release/firmware/board/stm32f405/ahrs-fw.elf
    CACHE FILEPATH "The cross-built firmware image the stm32_* tests check")
get_filename_component(_fw_dir ${AHRS_FIRMWARE_IMAGE} DIRECTORY)
set(AHRS_FIRMWARE_FAULT_IMAGE ${_fw_dir}/ahrs-fw-faulttest.elf
    CACHE FILEPATH "The fault-injection image (built next to the real one)")
set(AHRS_FIRMWARE_STACK_IMAGE ${_fw_dir}/ahrs-fw-stacktest.elf
    CACHE FILEPATH "The stack-overflow image (built next to the real one)")
set(AHRS_FIRMWARE_CLOCK_IMAGE ${_fw_dir}/ahrs-fw-clockfallback.elf
    CACHE FILEPATH "The forced clock fall-back image (built next to the real one)")
find_program(AHRS_ARM_GXX arm-none-eabi-g++)
find_program(AHRS_ARM_NM arm-none-eabi-nm)
find_program(AHRS_ARM_SIZE arm-none-eabi-size)
find_program(AHRS_ARM_OBJDUMP arm-none-eabi-objdump)
find_program(AHRS_QEMU_SYSTEM_ARM qemu-system-arm)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

add_test(NAME stm32_heap_forbidden
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DCXX=${AHRS_ARM_GXX}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/heap_probe
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/heap_forbidden.cmake)
set_tests_properties(stm32_heap_forbidden PROPERTIES LABELS "unit;firmware" TIMEOUT 120)

add_test(NAME stm32_image
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_image.py
                 --image ${AHRS_FIRMWARE_IMAGE} --nm ${AHRS_ARM_NM} --size ${AHRS_ARM_SIZE}
                 --max-flash 32768 --max-ram 8192)
set_tests_properties(stm32_image PROPERTIES LABELS "unit;firmware" TIMEOUT 60)

# A QEMU run of one image with qemu_boot.py (every run bounded by `timeout -s KILL` inside it).
function(ahrs_qemu_boot_test name image)
  add_test(NAME ${name}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_boot.py
                   --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${image} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS "qemu;firmware" TIMEOUT 60)
endfunction()

ahrs_qemu_boot_test(stm32_qemu_boot ${AHRS_FIRMWARE_IMAGE} --seconds 5 --min-status 4)
ahrs_qemu_boot_test(stm32_qemu_fault ${AHRS_FIRMWARE_FAULT_IMAGE} --seconds 7 --min-status 3
                    --fault udf --objdump ${AHRS_ARM_OBJDUMP})
# This image runs in real time (its 168 MHz tree matches QEMU's core clock; the others run about
# 10x fast on their assumed 16 MHz): 3 status sentences need just over 3 s.
ahrs_qemu_boot_test(stm32_qemu_clock_fallback ${AHRS_FIRMWARE_CLOCK_IMAGE} --seconds 6
                    --min-status 3
                    --clock-text "clock=hsi-pll fallback=1 sysclk=168000000 fault=hse-not-ready")
ahrs_qemu_boot_test(stm32_qemu_stack_overflow ${AHRS_FIRMWARE_STACK_IMAGE} --seconds 5
                    --min-status 3 --fault stack --nm ${AHRS_ARM_NM})

add_test(NAME stm32_qemu_rx
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_rx.py
                 --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${AHRS_FIRMWARE_IMAGE} --seconds 4)
set_tests_properties(stm32_qemu_rx PROPERTIES LABELS "qemu;firmware" TIMEOUT 60)

# The command channel in the real image: commands on -serial stdio, the replies checked.
add_test(NAME stm32_qemu_command
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_command.py
                 --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${AHRS_FIRMWARE_IMAGE} --seconds 5)
set_tests_properties(stm32_qemu_command PROPERTIES LABELS "qemu;firmware" TIMEOUT 60)

# The QEMU board variant: the image's sample path with codes from a host file (semihosting),
# its frames byte for byte against common's encoder on the host, in both forms; and the
# calibration digest over all 65536 codes, the M4's against the host's.
add_executable(qemu_vectors qemu_vectors.cpp)
target_link_libraries(qemu_vectors PRIVATE ahrs_common ahrs_warnings)
foreach(form checked paper)
  add_test(NAME stm32_qemu_adc_${form}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_adc.py frames
                   --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${_fw_dir}/ahrs-fw-qemu-${form}.elf
                   --form ${form} --vectors $<TARGET_FILE:qemu_vectors>
                   --board-sim $<TARGET_FILE:ahrs-board-sim>
                   --work ${CMAKE_CURRENT_BINARY_DIR}/qemu_adc_${form})
  set_tests_properties(stm32_qemu_adc_${form} PROPERTIES LABELS "qemu;firmware" TIMEOUT 90)
endforeach()
add_test(NAME stm32_qemu_flash_erase_gap
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_adc.py erase
                 --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${_fw_dir}/ahrs-fw-qemu-erase.elf
                 --vectors $<TARGET_FILE:qemu_vectors> --board-sim $<TARGET_FILE:ahrs-board-sim>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/qemu_flash_erase)
set_tests_properties(stm32_qemu_flash_erase_gap PROPERTIES LABELS "qemu;firmware" TIMEOUT 90)
add_test(NAME stm32_qemu_cal_digest
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/qemu_adc.py digest
                 --qemu ${AHRS_QEMU_SYSTEM_ARM} --image ${_fw_dir}/ahrs-fw-caldigest.elf
                 --vectors $<TARGET_FILE:qemu_vectors>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/qemu_cal_digest)
set_tests_properties(stm32_qemu_cal_digest PROPERTIES LABELS "qemu;firmware" TIMEOUT 120)
