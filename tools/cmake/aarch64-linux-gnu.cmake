# Toolchain file: cross-compile lqdg for the rig's board, aarch64 Linux (Debian 12, arm64),
# with Debian's cross compiler and multiarch libraries:
#   apt-get install g++-aarch64-linux-gnu qemu-user
#   dpkg --add-architecture arm64 && apt-get update   (for the :arm64 -dev packages)
# Used by the aarch64* presets (CMakePresets.json). Programs and tests built with it run on
# this machine under qemu-user: CMAKE_CROSSCOMPILING_EMULATOR makes ctest (and
# gtest_discover_tests) start them through qemu-aarch64.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(LQDG_TARGET_TRIPLE aarch64-linux-gnu)

find_program(LQDG_CROSS_CXX ${LQDG_TARGET_TRIPLE}-g++)
if(NOT LQDG_CROSS_CXX)
  message(FATAL_ERROR "${LQDG_TARGET_TRIPLE}-g++ not found: install the Debian package "
                      "g++-aarch64-linux-gnu (apt-get install g++-aarch64-linux-gnu)")
endif()
set(CMAKE_CXX_COMPILER ${LQDG_CROSS_CXX})
set(CMAKE_C_COMPILER ${LQDG_TARGET_TRIPLE}-gcc)

# Libraries and headers of the target: Debian multiarch puts them in /usr/lib/aarch64-linux-gnu
# and /usr/include (shared headers) or /usr/include/aarch64-linux-gnu; the cross toolchain's own
# sysroot is /usr/aarch64-linux-gnu. Header-only packages (Eigen, CLI11, nlohmann-json) come
# from the host's /usr/include and /usr/share.
set(CMAKE_FIND_ROOT_PATH /usr/${LQDG_TARGET_TRIPLE})
set(CMAKE_LIBRARY_ARCHITECTURE ${LQDG_TARGET_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# pkg-config: only the target's .pc files (and the architecture-independent ones).
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${LQDG_TARGET_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

find_program(LQDG_QEMU_AARCH64 qemu-aarch64)
if(LQDG_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${LQDG_QEMU_AARCH64};-L;/usr/${LQDG_TARGET_TRIPLE}")
else()
  message(STATUS "qemu-aarch64 not found (Debian package qemu-user): the aarch64 programs "
                 "build, but ctest cannot run them here")
endif()
