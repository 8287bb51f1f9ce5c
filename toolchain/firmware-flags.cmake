# Compiler and linker flags of the STM32F405 image, in one place: the cross toolchain file
# (arm-none-eabi.cmake), firmware_executable() (firmware.cmake) and the link tests in
# tests/firmware/board/stm32f405 all read them from here, so the tests check exactly what the image uses.
# Plain set() only: this file is also include()d by `cmake -P` scripts.

# Cortex-M4F with the single-precision FPU, hard-float calling convention.
set(AHRS_FW_MCU_FLAGS -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)

# C++ for the target: no exceptions, no RTTI, no thread-safe statics (single core, no RTOS),
# static destructors never registered; one section per function/object for --gc-sections.
set(AHRS_FW_CXX_FLAGS -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti
                      -fno-threadsafe-statics -fno-use-cxa-atexit -fno-unwind-tables
                      -fno-asynchronous-unwind-tables)

# Link-time optimisation: every target of the image is built with it (the toolchain file sets
# CMAKE_INTERPROCEDURAL_OPTIMIZATION, so CMake adds its -flto flags and uses gcc-ar for the
# libraries); it takes about 8 % off the image (17 700 -> 16 328 bytes when it was introduced).
# The link tests use these flags for the same effect.
set(AHRS_FW_LTO_FLAGS -flto)
# ... except syscalls.cpp (the heap guard): its _sbrk must be a plain object symbol. As LTO
# bitcode it is dropped before the C library's _sbrk_r asks for it, and a malloc then fails to
# link on `_sbrk' instead of on the guard's `ahrs_heap_is_forbidden' (stm32_heap_forbidden).
set(AHRS_FW_SYSCALLS_FLAGS -fno-lto)

# Link: our own start-up code (no crt0), newlib-nano, libnosys for the few syscalls newlib wants
# (our syscalls.cpp overrides _sbrk to forbid the heap), unused sections dropped.
set(AHRS_FW_LINK_FLAGS -nostartfiles -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections
                       -Wl,--no-warn-rwx-segments)
