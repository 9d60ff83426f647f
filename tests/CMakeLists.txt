# tests/: one folder per layer of the tree (docs/architecture.md), one test file per module.
# Shared helpers are in support/, reference data made by tools/python/ in data/; cli/ drives
# the programs end to end, lcm/ the LCM and Java side, net/ operator commands across a network,
# vm/ the tests that boot a real kernel, fuzz/ the libFuzzer targets, cross/ the aarch64
# comparison, package/ the Debian package.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# lqdg_add_test(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <labels...>])
# One executable per module (or a few modules of one layer); every gtest case becomes its own
# ctest test. Sources are relative to the calling folder; tests/ is on the include path
# ("support/...", "lcm/...").
function(lqdg_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE lqdg::core GTest::gtest_main lqdg_warnings ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    LQDG_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    LQDG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
endfunction()

# lqdg_program(<var> <target>): how a bash test starts <target>. Natively its file; in a cross
# build (the aarch64 preset) a generated wrapper that starts it under
# CMAKE_CROSSCOMPILING_EMULATOR (qemu-aarch64 -L <sysroot>), so the same scripts test the
# arm64 programs. Empty when a cross build has no emulator (the test is then not added). The
# wrappers are <calling folder's build dir>/emulated/<target>: a directory of programs by their
# names, as cli_readme wants one.
function(lqdg_program var target)
  if(NOT CMAKE_CROSSCOMPILING)
    set(${var} $<TARGET_FILE:${target}> PARENT_SCOPE)
  elseif(CMAKE_CROSSCOMPILING_EMULATOR)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "\" \"" emulator)
    set(wrapper ${CMAKE_CURRENT_BINARY_DIR}/emulated/${target})
    file(GENERATE OUTPUT ${wrapper}
         CONTENT "#!/bin/sh\nexec \"${emulator}\" \"$<TARGET_FILE:${target}>\" \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                          WORLD_READ WORLD_EXECUTE)
    set(${var} ${wrapper} PARENT_SCOPE)
  else()
    set(${var} "" PARENT_SCOPE)
  endif()
endfunction()

add_subdirectory(base)
add_subdirectory(config)
add_subdirectory(design)
add_subdirectory(control)
add_subdirectory(dronecan)
add_subdirectory(host)
add_subdirectory(sil)
add_subdirectory(cli)
add_subdirectory(lcm)
# lqdg-ident, the rig identification (label ident; Python, skipped without the venv).
add_subdirectory(ident)
# Operator commands across two network namespaces (label net).
add_subdirectory(net)
# The fuzz targets' seed corpora, replayed once (the fuzz preset runs libFuzzer on them).
add_subdirectory(fuzz)
# The Debian package, installed into a scratch root and run (label package).
add_subdirectory(package)
# Tests in the qemu VM (label vm).
add_subdirectory(vm)
