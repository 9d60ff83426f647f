# lqdg-bench: Google Benchmark executable (run it from the release preset: tools/bench-design.sh,
# tools/bench-loop.sh). lqdg-loop-count: the same loop code for callgrind
# (tools/count-loop-instructions.sh).
find_package(benchmark REQUIRED)
add_executable(lqdg-bench bench_design.cpp bench_loop.cpp)
target_link_libraries(lqdg-bench PRIVATE lqdg::core lqdg::design_instances benchmark::benchmark
                      lqdg_warnings)
add_executable(lqdg-loop-count loop_count.cpp)
target_link_libraries(lqdg-loop-count PRIVATE lqdg::core lqdg::design_instances lqdg_warnings)
set_target_properties(lqdg-bench lqdg-loop-count PROPERTIES
                      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
