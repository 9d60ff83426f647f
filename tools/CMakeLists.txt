find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# JSON <-> problem/solution conversion and the rig report, separate from main() so that
# tests/test_design_json.cpp can exercise it.
add_library(lqdg_design_json STATIC design_json.cpp)
target_include_directories(lqdg_design_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lqdg_design_json PUBLIC lqdg::core lqdg::design_instances nlohmann_json::nlohmann_json
                      PRIVATE lqdg_warnings)

# lqdg-design: solve / gamma / rig (see tools/lqdg_design.cpp --help).
add_executable(lqdg-design lqdg_design.cpp)
target_link_libraries(lqdg-design PRIVATE lqdg_design_json CLI11::CLI11 lqdg::config lqdg_warnings)
target_compile_definitions(lqdg-design PRIVATE LQDG_VERSION="${PROJECT_VERSION}")
set_target_properties(lqdg-design PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# lqdg-candump: candump logs -> DroneCAN transfers as JSON lines. The decoder is a library so
# that tests/test_candump.cpp and the fuzzer (tests/fuzz/) drive it directly.
add_library(lqdg_candump_decode STATIC candump_decode.cpp)
target_include_directories(lqdg_candump_decode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lqdg_candump_decode PUBLIC lqdg::core nlohmann_json::nlohmann_json
                      PRIVATE lqdg_warnings)
add_executable(lqdg-candump lqdg_candump.cpp)
target_link_libraries(lqdg-candump PRIVATE lqdg_candump_decode CLI11::CLI11 lqdg_warnings)
target_compile_definitions(lqdg-candump PRIVATE LQDG_VERSION="${PROJECT_VERSION}")
set_target_properties(lqdg-candump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# lqdg-cmd: operator commands for lqdg-fw over LCM.
if(TARGET lqdg::lcm_types)
  add_executable(lqdg-cmd lqdg_cmd.cpp)
  target_link_libraries(lqdg-cmd PRIVATE lqdg::core lqdg::lcm_types CLI11::CLI11 lqdg_warnings)
  set_target_properties(lqdg-cmd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
