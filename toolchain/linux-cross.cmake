# Shared part of the host cross toolchains (aarch64-linux-gnu.cmake, arm-linux-gnueabihf.cmake):
# Debian's cross compilers and multiarch libraries. The including file sets AHRS_CROSS_TRIPLET,
# AHRS_CROSS_QEMU and CMAKE_SYSTEM_PROCESSOR.
#
# Multiarch puts the target's libraries and CMake packages on the build machine itself
# (/usr/lib/<triplet>, installed by `scripts/setup --cross`), so there is no sysroot: the target's
# directories are chosen by CMAKE_LIBRARY_ARCHITECTURE, and the build machine's own
# (/usr/lib/x86_64-linux-gnu) are never searched. Architecture-independent packages (Eigen, CLI11)
# come from /usr/share as in a native build.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${AHRS_CROSS_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${AHRS_CROSS_TRIPLET}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${AHRS_CROSS_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)

# Tests and gtest discovery run the target's programs through qemu-user. Programs that a test
# starts in turn (the CLI tests start `ahrs` through a shell) reach qemu through binfmt_misc,
# which `scripts/setup --cross` registers. qemu finds the target's dynamic loader and libraries in
# the multiarch directories of /, hence no -L.
find_program(AHRS_CROSS_EMULATOR ${AHRS_CROSS_QEMU} REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${AHRS_CROSS_EMULATOR})

# pkg-config, where a package needs it, must read the target's .pc files.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${AHRS_CROSS_TRIPLET}/pkgconfig:/usr/share/pkgconfig)
