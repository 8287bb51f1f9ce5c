# Strapdown AHRS: one CMake tree, two preset families (see CMakePresets.json).
#   host-*  native: common, hal/linux, hal/fake, the firmware on Linux (ahrs-board-sim), host, tests
#   fw-*    cross (toolchain/arm-none-eabi.cmake): common, hal/stm32f4, firmware for the STM32F405
cmake_minimum_required(VERSION 3.25)
project(strapdown_ahrs VERSION 0.1.0 DESCRIPTION "Strapdown attitude and heading reference system"
        LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The firmware is the bare-metal (Generic) target; a host build cross-compiled for arm64 or armhf
# Linux (presets host-arm64, host-armhf) is a host build like the native one.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set(AHRS_TARGET_FIRMWARE ON)
else()
  set(AHRS_TARGET_FIRMWARE OFF)
  include(GNUInstallDirs)
endif()

option(AHRS_SANITIZE "Build host code with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AHRS_BUILD_TESTS "Build the tests and benchmarks (host only)" ON)

# Warnings for every target of ours.
add_library(ahrs_warnings INTERFACE)
target_compile_options(ahrs_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
                                               -Wold-style-cast -Wcast-align -Wnull-dereference)

if(AHRS_SANITIZE AND NOT AHRS_TARGET_FIRMWARE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(common)
add_subdirectory(hal)
add_subdirectory(firmware)
if(NOT AHRS_TARGET_FIRMWARE)
  # Found here so that its imported target is visible to host/ and tests/ alike.
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  add_subdirectory(host)
  if(AHRS_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
endif()
# Installation and the Debian packages of both families (cpack -G DEB).
add_subdirectory(packaging)
