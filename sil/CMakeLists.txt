# sil: the software-in-the-loop simulator: the simulated rig and the lqdg-sil executable.

# The simulated rig, header-only: plant dynamics (plant.hpp), disturbance torques
# (disturbance.hpp) and the AHRS sensor model (ahrs_model.hpp); included as "sil/....hpp".
add_library(lqdg_sil INTERFACE)
add_library(lqdg::sil ALIAS lqdg_sil)
target_include_directories(lqdg_sil INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(lqdg_sil INTERFACE lqdg::core)

# lqdg-sil: the flight stack (include/lqdg/flight/stack.hpp) against the simulated rig.
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
add_library(lqdg_sil_host STATIC scenario.cpp outputs.cpp)
target_link_libraries(lqdg_sil_host PUBLIC lqdg::sil nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus lqdg_warnings)
target_compile_definitions(lqdg_sil_host PRIVATE LQDG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set(LQDG_SIL_SCENARIO_DIR "${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

add_executable(lqdg-sil lqdg_sil.cpp)
target_link_libraries(lqdg-sil PRIVATE lqdg_sil_host lqdg::config lqdg::design_instances
                      CLI11::CLI11 lqdg_warnings)
target_compile_definitions(lqdg-sil PRIVATE LQDG_SIL_SCENARIO_DIR="${LQDG_SIL_SCENARIO_DIR}")
if(TARGET lqdg::telemetry_lcm)
  target_link_libraries(lqdg-sil PRIVATE lqdg::telemetry_lcm)
  target_compile_definitions(lqdg-sil PRIVATE LQDG_SIL_WITH_LCM=1)
else()
  target_compile_definitions(lqdg-sil PRIVATE LQDG_SIL_WITH_LCM=0)
endif()
set_target_properties(lqdg-sil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# lqdg-rig-sim: the simulated rig as DroneCAN devices on a SocketCAN interface, for lqdg-fw
# (the VM test bench flies the two against each other on vcan0).
add_executable(lqdg-rig-sim lqdg_rig_sim.cpp)
target_link_libraries(lqdg-rig-sim PRIVATE lqdg_sil_host lqdg::config lqdg::socketcan lqdg_rt
                      CLI11::CLI11 lqdg_warnings)
set_target_properties(lqdg-rig-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
