# Toolchain file: cross-compile lqdg for the rig's board, aarch64 Linux (Debian 12, arm64),
# with Debian's cross compiler:
#   apt-get install g++-aarch64-linux-gnu qemu-user
# Used by the aarch64* presets (CMakePresets.json). Programs and tests built with it run on
# this machine under qemu-user: CMAKE_CROSSCOMPILING_EMULATOR makes ctest (and
# gtest_discover_tests) start them through qemu-aarch64.
#
# Two modes:
# - LQDG_TARGET_SYSROOT set (the aarch64 and aarch64-release presets): everything the build
#   finds — libraries, headers, CMake packages, pkg-config files — comes from that directory,
#   an arm64 sysroot unpacked from Debian's arm64 packages by tools/scripts/arm64-sysroot.sh
#   (LCM, toml++, GLib, GoogleTest and their runtime libraries; the host's header-only Eigen,
#   CLI11 and nlohmann-json linked in). The host's /usr/include is never searched. qemu-user
#   runs the programs with that directory as their root (-L), so they load the arm64 liblcm.
# - without it (the aarch64-core preset: the core and its digest only, which need nothing but
#   Eigen): header-only packages from the host, the cross compiler's own libraries.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(LQDG_TARGET_TRIPLE aarch64-linux-gnu)
# try_compile projects read this file again; they need the sysroot too.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES LQDG_TARGET_SYSROOT)

find_program(LQDG_CROSS_CXX ${LQDG_TARGET_TRIPLE}-g++)
if(NOT LQDG_CROSS_CXX)
  message(FATAL_ERROR "${LQDG_TARGET_TRIPLE}-g++ not found: install the Debian package "
                      "g++-aarch64-linux-gnu (apt-get install g++-aarch64-linux-gnu)")
endif()
set(CMAKE_CXX_COMPILER ${LQDG_CROSS_CXX})
set(CMAKE_C_COMPILER ${LQDG_TARGET_TRIPLE}-gcc)
set(CMAKE_LIBRARY_ARCHITECTURE ${LQDG_TARGET_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)  # lcm-gen, javac, python: the host's
find_program(LQDG_QEMU_AARCH64 qemu-aarch64)

if(LQDG_TARGET_SYSROOT)
  if(NOT EXISTS "${LQDG_TARGET_SYSROOT}/.complete")
    message(FATAL_ERROR "The arm64 sysroot ${LQDG_TARGET_SYSROOT} is missing or incomplete. "
                        "Make it with `tools/quickstart board` (installs what it needs) or "
                        "`tools/scripts/arm64-sysroot.sh ${LQDG_TARGET_SYSROOT}`.")
  endif()
  set(sysroot "${LQDG_TARGET_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${sysroot}" /usr/${LQDG_TARGET_TRIPLE})
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
  # pkg-config: only the sysroot's .pc files, their paths prefixed with it. The sysroot's
  # /usr/include is on the path explicitly: pkg-config drops -I/usr/include (a system
  # directory) from lcm.pc before prefixing it.
  set(ENV{PKG_CONFIG_LIBDIR}
      "${sysroot}/usr/lib/${LQDG_TARGET_TRIPLE}/pkgconfig:${sysroot}/usr/share/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "")
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${sysroot}")
  set(CMAKE_CXX_FLAGS_INIT "-isystem ${sysroot}/usr/include")
  # The linker resolves the libraries' own dependencies (liblcm -> libglib) in the sysroot;
  # nothing of it is recorded in the binaries (no rpath).
  set(lqdg_rpath_link
      "-Wl,-rpath-link,${sysroot}/usr/lib/${LQDG_TARGET_TRIPLE}:${sysroot}/lib/${LQDG_TARGET_TRIPLE}")
  set(CMAKE_EXE_LINKER_FLAGS_INIT "${lqdg_rpath_link}")
  set(CMAKE_SHARED_LINKER_FLAGS_INIT "${lqdg_rpath_link}")
  if(LQDG_QEMU_AARCH64)
    set(CMAKE_CROSSCOMPILING_EMULATOR "${LQDG_QEMU_AARCH64};-L;${sysroot}")
  endif()
else()
  # Libraries and headers of the target: the cross toolchain's sysroot /usr/aarch64-linux-gnu;
  # header-only packages (Eigen) from the host's /usr/include and /usr/share.
  set(CMAKE_FIND_ROOT_PATH /usr/${LQDG_TARGET_TRIPLE})
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
  set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${LQDG_TARGET_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "")
  if(LQDG_QEMU_AARCH64)
    set(CMAKE_CROSSCOMPILING_EMULATOR "${LQDG_QEMU_AARCH64};-L;/usr/${LQDG_TARGET_TRIPLE}")
  endif()
endif()
if(NOT LQDG_QEMU_AARCH64)
  message(STATUS "qemu-aarch64 not found (Debian package qemu-user): the aarch64 programs "
                 "build, but ctest cannot run them here")
endif()
