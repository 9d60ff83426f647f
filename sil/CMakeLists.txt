# sil: the software-in-the-loop simulator: the simulated rig and the lqdg-sil executable.

# The models of the simulated rig, header-only: plant dynamics (plant.hpp), disturbance torques
# (disturbance.hpp), the AHRS sensor model (ahrs_model.hpp), the ESCs (sim_escs.hpp) and the
# bus (sim_bus.hpp); included as "sil/....hpp". Unit tests use them without the host library.
add_library(lqdg_sil INTERFACE)
add_library(lqdg::sil ALIAS lqdg_sil)
target_include_directories(lqdg_sil INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(lqdg_sil INTERFACE lqdg::core)

# The SIL's compiled part: the assembled rig both programs fly (sim_rig.cpp: SimRig), one
# scenario flight of the flight stack against it (simulation.cpp), scenario files and outputs.
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
add_library(lqdg_sil_host STATIC sim_rig.cpp simulation.cpp scenario.cpp outputs.cpp sweep.cpp)
# (lqdg::design_instances: sweep.cpp's design_for_tau designs gains per drawn rotor)
target_link_libraries(lqdg_sil_host PUBLIC lqdg::sil lqdg_host_io lqdg_excitation nlohmann_json::nlohmann_json
                      lqdg::design_instances
                      PRIVATE lqdg_warnings)

# lqdg-sil: the flight stack (include/lqdg/flight/stack.hpp) against the simulated rig.
add_executable(lqdg-sil lqdg_sil.cpp)
target_link_libraries(lqdg-sil PRIVATE lqdg_sil_host lqdg_flight_setup lqdg::design_instances
                      lqdg_cli lqdg_warnings)
if(TARGET lqdg::telemetry_lcm)
  target_link_libraries(lqdg-sil PRIVATE lqdg::telemetry_lcm)
  target_compile_definitions(lqdg-sil PRIVATE LQDG_SIL_WITH_LCM=1)
else()
  target_compile_definitions(lqdg-sil PRIVATE LQDG_SIL_WITH_LCM=0)
endif()
set_target_properties(lqdg-sil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# lqdg-sweep: Monte Carlo sweeps of lqdg-sil's flights over drawn rig parameters, across threads
# and shards (sweep.cpp; docs/robustness.md). In sil/ because it is the simulator run many times.
add_executable(lqdg-sweep lqdg_sweep.cpp)
target_link_libraries(lqdg-sweep PRIVATE lqdg_sil_host lqdg_flight_setup lqdg::design_instances
                      lqdg_cli Threads::Threads lqdg_warnings)
set_target_properties(lqdg-sweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# lqdg-rig-sim: the simulated rig as DroneCAN devices on a SocketCAN interface, for lqdg-fw
# (the VM test bench flies the two against each other on vcan0).
add_executable(lqdg-rig-sim lqdg_rig_sim.cpp)
target_link_libraries(lqdg-rig-sim PRIVATE lqdg_sil_host lqdg::config lqdg::socketcan lqdg_rt
                      lqdg_cli lqdg_warnings)
set_target_properties(lqdg-rig-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# On the board too (a bench without the rig), so it is installed and packaged; lqdg-sil is a
# desktop program (plots) and is not.
include(GNUInstallDirs)
install(TARGETS lqdg-rig-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
