# Cross toolchain for the sensor board: STM32F405 (Cortex-M4F, hard float), bare metal.
# The flags themselves live in firmware-flags.cmake (shared with the link tests).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "")
# Compiler checks link a full program, which needs our startup code; check a library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

include(${CMAKE_CURRENT_LIST_DIR}/firmware-flags.cmake)
list(JOIN AHRS_FW_MCU_FLAGS " " AHRS_MCU_FLAGS)
list(JOIN AHRS_FW_CXX_FLAGS " " _ahrs_cxx_flags)
set(CMAKE_C_FLAGS_INIT "${AHRS_MCU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${AHRS_MCU_FLAGS} ${_ahrs_cxx_flags}")
set(CMAKE_ASM_FLAGS_INIT "${AHRS_MCU_FLAGS} -x assembler-with-cpp")
# The image's link flags (-nostartfiles, specs, --gc-sections) come from firmware_executable()
# as target options, so that they hold even in a build tree configured with older cached flags.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${AHRS_MCU_FLAGS}")

# Link-time optimisation for every target (firmware-flags.cmake, AHRS_FW_LTO_FLAGS). Symbols that
# only assembly references must be [[gnu::used]] (startup.cpp: ahrs_fault_entry).
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
