cmake_minimum_required(VERSION 3.25)
project(lqdg VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "LQIR-DG / LQR attitude control core for a 3-DoF quadrotor rig")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ccache (Debian's package) when it is there: the Eigen-heavy units take minutes each, and a
# rebuild of the same sources (another preset's, CI's on the same machine) is then a cache hit.
# Paths are made relative to the source tree (CCACHE_BASEDIR) and the working directory is left
# out of the hash (CCACHE_NOHASHDIR), so a clone in another directory - CI's clean clone -
# reuses what this one compiled, debug builds included.
find_program(LQDG_CCACHE ccache)
if(LQDG_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CMAKE_COMMAND};-E;env;CCACHE_BASEDIR=${CMAKE_SOURCE_DIR};CCACHE_NOHASHDIR=1;${LQDG_CCACHE}")
endif()

option(LQDG_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(LQDG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LQDG_BUILD_TESTS "Build the test suite" ON)
option(LQDG_BUILD_BENCHMARKS "Build lqdg-bench (needs Google Benchmark)" ON)
option(LQDG_BUILD_TOOLS "Build the host tools (lqdg-design, ...)" ON)
option(LQDG_BUILD_FUZZ "Build only the libFuzzer targets (clang; the fuzz preset)" OFF)

# Warnings for everything this project compiles (not for the header-only target's users).
add_library(lqdg_warnings INTERFACE)
target_compile_options(lqdg_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  $<$<BOOL:${LQDG_WERROR}>:-Werror>)

# GCC 12's middle end reports -Wmaybe-uninitialized and -Warray-bounds inside Eigen's own
# code for the project's small bounded matrices: SelfAdjointEigenSolver's eigenvector storage
# (12x12 work matrices) and the SSE packet loads of 2x1 and 3x1 float products. They are
# false positives (the storage is written before it is read, and the packet loads are masked)
# and they appear only where the solvers are instantiated, so they are silenced in exactly
# those files: lqdg_eigen_instances(<files...>) in the directory that compiles them. Every
# other file keeps both warnings, as errors in CI.
function(lqdg_eigen_instances)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS
                                "-Wno-maybe-uninitialized;-Wno-array-bounds")
  endif()
endfunction()

if(LQDG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# The header-only control core: Eigen and the C++ standard library only.
add_library(lqdg_core INTERFACE)
add_library(lqdg::core ALIAS lqdg_core)
target_include_directories(lqdg_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(lqdg_core INTERFACE Eigen3::Eigen)
target_compile_features(lqdg_core INTERFACE cxx_std_20)

option(LQDG_CORE_ONLY "Build only the core and its cross-architecture digest (tests/cross)" OFF)
string(TOUPPER "${CMAKE_BUILD_TYPE}" LQDG_BUILD_TYPE_UPPER)

# The aarch64-core preset (and its host twin) builds the core and the digest program only: no
# library of src/ needs to exist for the target.
if(LQDG_CORE_ONLY)
  enable_testing()
  add_subdirectory(tests/cross)
  return()
endif()

# The fuzz preset builds the libFuzzer targets and nothing else (tests/fuzz/CMakeLists.txt).
if(LQDG_BUILD_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()

# The build tree mirrors the install layout next to bin/, so the programs find what they ship
# relative to themselves (src/install_paths.cpp) whether run from here or installed:
# etc/lqdg/rig.toml and share/lqdg/{plot_sil.py,plot_sweep.py,scenarios} are links into the
# source tree.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/etc/lqdg ${CMAKE_BINARY_DIR}/share/lqdg)
foreach(link IN ITEMS "etc/lqdg/rig.toml|config/rig.toml"
                      "share/lqdg/plot_sil.py|tools/python/plot_sil.py"
                      "share/lqdg/plot_sweep.py|tools/python/plot_sweep.py"
                      "share/lqdg/scenarios|sil/scenarios")
  string(REPLACE "|" ";" pair "${link}")
  list(GET pair 0 to)
  list(GET pair 1 from)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${from} ${CMAKE_BINARY_DIR}/${to} SYMBOLIC)
endforeach()

add_subdirectory(src)
if(LQDG_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
add_subdirectory(firmware)
add_subdirectory(sil)

if(LQDG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LQDG_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
