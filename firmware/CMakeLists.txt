# lqdg-fw: the rig's flight controller (docs/firmware.md). Linux only: SocketCAN, LCM, RT.
#   runner.cpp   the Firmware class: the flight stack's real-time loop thread on SocketCAN/LCM
#   console.cpp  the log and status lines and the JSON summary (their format is an interface)
#   main.cpp     the flags, the configuration and the gains, the main thread's printing
find_package(CLI11 REQUIRED)
add_executable(lqdg-fw main.cpp runner.cpp console.cpp)
target_include_directories(lqdg-fw PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lqdg-fw PRIVATE lqdg_flight_setup lqdg::design_instances lqdg::socketcan
                      lqdg::telemetry_lcm lqdg_command_lcm lqdg_rt lqdg_cli lqdg_warnings)
target_compile_definitions(lqdg-fw PRIVATE LQDG_VERSION="${PROJECT_VERSION}")
set_target_properties(lqdg-fw PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS lqdg-fw RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/config/rig.toml DESTINATION etc/lqdg)
install(FILES lqdg-fw.service DESTINATION lib/systemd/system)
