find_package(CLI11 REQUIRED)
include(GNUInstallDirs)

# tools/: the programs' thin mains over the libraries of src/ (and scripts: quickstart, lcm-spy,
# python/, scripts/, cmake/).

# lqdg-design: solve / gamma / rig (see tools/lqdg_design.cpp --help).
add_executable(lqdg-design lqdg_design.cpp)
target_link_libraries(lqdg-design PRIVATE lqdg_design_report lqdg_cli lqdg::config lqdg_warnings)
target_compile_definitions(lqdg-design PRIVATE LQDG_VERSION="${PROJECT_VERSION}")
set_target_properties(lqdg-design PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS lqdg-design RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# lqdg-candump: candump logs -> DroneCAN transfers as JSON lines (src/candump_decode.cpp).
add_executable(lqdg-candump lqdg_candump.cpp)
target_link_libraries(lqdg-candump PRIVATE lqdg_candump_decode lqdg_cli lqdg_host_io lqdg_warnings)
target_compile_definitions(lqdg-candump PRIVATE LQDG_VERSION="${PROJECT_VERSION}")
set_target_properties(lqdg-candump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS lqdg-candump RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# lqdg-cmd: the operator's tool for lqdg-fw over LCM (keygen, commands, hold, console).
if(TARGET lqdg::lcm_types)
  add_executable(lqdg-cmd lqdg_cmd.cpp)
  target_link_libraries(lqdg-cmd PRIVATE lqdg_operator_link lqdg::config lqdg_rt lqdg_cli CLI11::CLI11 lqdg_warnings)
  set_target_properties(lqdg-cmd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS lqdg-cmd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # lqdg-log-record: `lqdg-log record` (the Python lqdg-log runs it): LCM channels into a
  # standard LCM log, with the lost messages per channel (src/log_recorder.cpp).
  add_executable(lqdg-log-record lqdg_log_record.cpp)
  target_link_libraries(lqdg-log-record PRIVATE lqdg_log_recorder lqdg_rt lqdg_cli lqdg_host_io
                        lqdg_warnings)
  set_target_properties(lqdg-log-record PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS lqdg-log-record RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
