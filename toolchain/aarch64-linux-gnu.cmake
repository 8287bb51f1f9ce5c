# Host program for arm64 embedded Linux (Raspberry Pi 4/CM4 on a 64-bit OS, Jetson, i.MX8):
# Debian's g++-aarch64-linux-gnu, tests under qemu-aarch64-static. Preset host-arm64.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(AHRS_CROSS_TRIPLET aarch64-linux-gnu)
set(AHRS_CROSS_QEMU qemu-aarch64-static)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
