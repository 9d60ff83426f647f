# src/: every compiled library of lqdg, the hosted side (namespace lqdg::host, headers in
# src/include/lqdg/host/): file formats (TOML config, JSON design problems, candump logs), the
# design report, the OS (SocketCAN, real-time threads) and LCM (telemetry, commands), plus the
# explicit instantiations of the core's heavy templates. No program logic: each program in
# tools/, sil/ and firmware/ is a thin main over these. docs/architecture.md has the map.
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

include(GNUInstallDirs)

# Input files of every program: whole-file reads with their checks, the one strict TOML
# reader (rig config, SIL scenarios), and the install-relative lookup of shipped files (the
# installed defaults are compiled in; no path of this build machine is).
add_library(lqdg_host_io STATIC text_file.cpp text_format.cpp toml_reader.cpp install_paths.cpp)
target_include_directories(lqdg_host_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_host_io PUBLIC tomlplusplus::tomlplusplus PRIVATE lqdg_warnings)
set_source_files_properties(install_paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "LQDG_INSTALL_SYSCONFDIR=\"${CMAKE_INSTALL_FULL_SYSCONFDIR}\";LQDG_INSTALL_DATADIR=\"${CMAKE_INSTALL_FULL_DATADIR}\"")

# Identification excitation signals (chirp, PRBS) and their checks: the SIL's [[excitation]]
# scenarios and `lqdg-cmd hold --excite` (docs/identification.md).
add_library(lqdg_excitation STATIC excitation.cpp)
target_link_libraries(lqdg_excitation PUBLIC lqdg_host_io lqdg::core PRIVATE lqdg_warnings)

# The build's identity for --version: version, git revision (re-read at every build by
# tools/cmake/build_info.cmake into a generated header), build type, target, compiler.
set(LQDG_GIT_REVISION "" CACHE STRING "git revision for --version when the tree has no .git")
set(lqdg_build_info_header ${CMAKE_CURRENT_BINARY_DIR}/generated/lqdg_build_info.hpp)
add_custom_target(lqdg_build_info_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${lqdg_build_info_header}
          -DREVISION=${LQDG_GIT_REVISION} -P ${PROJECT_SOURCE_DIR}/tools/cmake/build_info.cmake
  BYPRODUCTS ${lqdg_build_info_header}
  COMMENT "git revision for --version"
  VERBATIM)
add_library(lqdg_build_info STATIC build_info.cpp)
add_dependencies(lqdg_build_info lqdg_build_info_header)
target_include_directories(lqdg_build_info PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
if(CMAKE_BUILD_TYPE)
  set(lqdg_build_type "${CMAKE_BUILD_TYPE}")
else()
  set(lqdg_build_type "no build type")
endif()
target_compile_definitions(lqdg_build_info PRIVATE
  LQDG_VERSION="${PROJECT_VERSION}" LQDG_BUILD_TYPE="${lqdg_build_type}"
  LQDG_SYSTEM="${CMAKE_SYSTEM_PROCESSOR}-linux"
  LQDG_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
target_link_libraries(lqdg_build_info PRIVATE lqdg_warnings)

# The programs' shared command-line conventions (CLI11): finite-number flags with their range
# in --help, one parse-and-exit with exit code 2 for a usage error, bounded quoting.
find_package(CLI11 REQUIRED)
add_library(lqdg_cli STATIC cli.cpp)
target_include_directories(lqdg_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_cli PUBLIC CLI11::CLI11 PRIVATE lqdg_host_io lqdg_warnings)

# TOML rig configuration loader: config/rig.toml -> lqdg::RigConfig (validated).
add_library(lqdg_config STATIC config_toml.cpp)
add_library(lqdg::config ALIAS lqdg_config)
target_include_directories(lqdg_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_config PUBLIC lqdg::core lqdg_host_io PRIVATE lqdg_warnings)

# Explicit instantiations of the header-only design functions, compiled once per build for the
# tests and tools (include/lqdg/design/instances.hpp explains why).
add_library(lqdg_design_instances STATIC design_instances_double.cpp design_instances_float.cpp
            loop_instances.cpp)
lqdg_eigen_instances(design_instances_double.cpp design_instances_float.cpp)
add_library(lqdg::design_instances ALIAS lqdg_design_instances)
target_link_libraries(lqdg_design_instances PUBLIC lqdg::core PRIVATE lqdg_warnings)

# What a design that solves may still do badly (saturated, slow or too fast modes), said by
# the design report and by every program that flies before it does.
add_library(lqdg_design_flags STATIC design_flags.cpp)
target_include_directories(lqdg_design_flags PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_design_flags PUBLIC lqdg::core PRIVATE lqdg_host_io lqdg_warnings)

# The configuration and the designed gains of a program that flies (lqdg-fw, lqdg-sil).
add_library(lqdg_flight_setup STATIC flight_setup.cpp)
target_include_directories(lqdg_flight_setup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_flight_setup PUBLIC lqdg::config lqdg::design_instances
                      lqdg_design_flags PRIVATE lqdg_warnings)

# LCM telemetry (issue 6; docs/telemetry.md): the message types of lcm/*.lcm, generated at
# build time into <build>/lcm (C++ headers: lqdg::lcm_types; the Java jar for lcm-spy:
# lqdg_lcm_java), and the publisher (a lock-free queue drained by its own thread).
add_subdirectory(${PROJECT_SOURCE_DIR}/lcm ${PROJECT_BINARY_DIR}/lcm)
find_package(Threads REQUIRED)
add_library(lqdg_telemetry_lcm STATIC telemetry_lcm.cpp)
add_library(lqdg::telemetry_lcm ALIAS lqdg_telemetry_lcm)
target_include_directories(lqdg_telemetry_lcm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_telemetry_lcm PUBLIC lqdg::core lqdg::lcm_types Threads::Threads
                      PRIVATE lqdg_warnings)

# The flight recorder (lqdg-log record, issue 14): LCM channels into a standard LCM log with a
# large receive queue, and the lost messages per channel from step numbers and stats_t.
add_library(lqdg_log_recorder STATIC log_recorder.cpp)
target_include_directories(lqdg_log_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_log_recorder PUBLIC lqdg::lcm_types lqdg_host_io PRIVATE lqdg_warnings)

# SocketCAN driver (issue 5; docs/socketcan.md): the core's CanBus on a Linux CAN_RAW socket.
add_library(lqdg_socketcan STATIC socketcan.cpp)
add_library(lqdg::socketcan ALIAS lqdg_socketcan)
target_include_directories(lqdg_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_socketcan PUBLIC lqdg::core PRIVATE lqdg_warnings)

# Operator commands (docs/security.md). command_auth: keys and key files, the MAC over a
# command's canonical bytes and over the firmware's answer, the replay guard and its state
# file's format, the verifier; cryptography from libsodium (Debian libsodium-dev, pkg-config
# "libsodium": crypto_auth, HMAC-SHA-512-256). command_lcm: the firmware's command reader (LCM
# thread, queues to the loop, answers, the counter file's writer). operator_link: lqdg-cmd's
# side (the sender's counter, signing, answers, hold and console).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LQDG_SODIUM QUIET IMPORTED_TARGET GLOBAL libsodium)
if(NOT LQDG_SODIUM_FOUND)
  message(FATAL_ERROR "pkg-config cannot find libsodium: it authenticates operator commands. "
                      "Install the Debian package libsodium-dev (apt-get install libsodium-dev).")
endif()
add_library(lqdg_command_auth STATIC command_auth.cpp)
target_include_directories(lqdg_command_auth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_command_auth PUBLIC lqdg::core lqdg::lcm_types lqdg_host_io
                      PkgConfig::LQDG_SODIUM PRIVATE lqdg_warnings)
add_library(lqdg_command_lcm STATIC command_lcm.cpp)
target_include_directories(lqdg_command_lcm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_command_lcm PUBLIC lqdg_command_auth lqdg_telemetry_lcm Threads::Threads
                      PRIVATE lqdg_warnings)
add_library(lqdg_operator_link STATIC operator_link.cpp)
target_include_directories(lqdg_operator_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_operator_link PUBLIC lqdg_command_lcm lqdg_excitation PRIVATE lqdg_warnings)

# The real-time thread set-up (SCHED_FIFO, mlockall, absolute-deadline periodic timer).
add_library(lqdg_rt STATIC rt.cpp)
target_include_directories(lqdg_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_rt PUBLIC lqdg_socketcan Threads::Threads PRIVATE lqdg_warnings)

# JSON <-> design problem/solution (lqdg-design solve/gamma; tests and the fuzzers link it too).
add_library(lqdg_design_json STATIC design_json.cpp design_json_solve.cpp)
target_include_directories(lqdg_design_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_design_json PUBLIC lqdg::core lqdg::design_instances lqdg_host_io
                      nlohmann_json::nlohmann_json PRIVATE lqdg_warnings)

# What the implemented loop guarantees: exact discrete H-infinity norms, the LQIR-DG
# certificate and the margins at the plant input (docs/robustness.md; lqdg-design rig, lqdg-sweep).
add_library(lqdg_robustness STATIC robustness.cpp)
lqdg_eigen_instances(robustness.cpp)
target_include_directories(lqdg_robustness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_robustness PUBLIC lqdg::core lqdg::design_instances PRIVATE lqdg_warnings)

# The rig report (table and JSON) and the generated gains header (lqdg-design rig).
add_library(lqdg_design_report STATIC design_report.cpp gains_header.cpp)
target_include_directories(lqdg_design_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_design_report PUBLIC lqdg_design_json lqdg_design_flags lqdg_robustness
                      PRIVATE lqdg_warnings)

# candump logs -> DroneCAN transfers as JSON (lqdg-candump, its tests, the fuzzer, the VM test).
add_library(lqdg_candump_decode STATIC candump_decode.cpp)
target_include_directories(lqdg_candump_decode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_candump_decode PUBLIC lqdg::core nlohmann_json::nlohmann_json
                      PRIVATE lqdg_warnings)
