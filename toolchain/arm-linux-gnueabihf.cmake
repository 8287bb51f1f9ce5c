# Host program for armhf embedded Linux (32-bit ARMv7 hard float: Raspberry Pi OS 32-bit, older
# i.MX6 boards): Debian's g++-arm-linux-gnueabihf, tests under qemu-arm-static. Preset host-armhf.
# Debian's armhf baseline is ARMv7-A + VFPv3-D16 + Thumb-2, which the compiler targets by default.
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(AHRS_CROSS_TRIPLET arm-linux-gnueabihf)
set(AHRS_CROSS_QEMU qemu-arm-static)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
