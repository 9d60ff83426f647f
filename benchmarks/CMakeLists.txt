# lqdg-bench: Google Benchmark executable (run it from the release preset: tools/scripts/bench-design.sh,
# tools/scripts/bench-loop.sh). lqdg-loop-count: the same loop code for callgrind
# (tools/scripts/count-loop-instructions.sh). bench_can.cpp: DroneCAN frames per second.
find_package(benchmark REQUIRED)
add_executable(lqdg-bench bench_design.cpp bench_loop.cpp bench_can.cpp)
target_link_libraries(lqdg-bench PRIVATE lqdg::core lqdg::design_instances benchmark::benchmark
                      lqdg_warnings)
add_executable(lqdg-loop-count loop_count.cpp)
target_link_libraries(lqdg-loop-count PRIVATE lqdg::core lqdg::design_instances lqdg_warnings)
# lqdg-can-count: the DroneCAN paths for callgrind (tools/scripts/count-can-instructions.sh).
add_executable(lqdg-can-count can_count.cpp)
target_link_libraries(lqdg-can-count PRIVATE lqdg::core lqdg_warnings)
# lqdg-design-count: the roll-axis gain synthesis and its parts for callgrind
# (tools/scripts/count-design-instructions.sh).
add_executable(lqdg-design-count design_count.cpp)
target_link_libraries(lqdg-design-count PRIVATE lqdg::core lqdg::design_instances lqdg_warnings)
target_compile_definitions(lqdg-design-count PRIVATE LQDG_COUNT_STABLE)
set_target_properties(lqdg-bench lqdg-loop-count lqdg-can-count lqdg-design-count PROPERTIES
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
