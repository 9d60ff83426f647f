# Fuzz targets (libFuzzer entry point LLVMFuzzerTestOneInput) over the DroneCAN receive path,
# lqdg-candump's reader and the firmware's operator command decoder and verifier, with
# committed seed corpora in corpus/ (tools/python/make_fuzz_corpus.py,
# tools/python/make_command_vectors.py).
#
#  * LQDG_BUILD_FUZZ=ON (the `fuzz` preset, clang-14): real libFuzzer binaries under ASan+UBSan;
#    ctest runs each for LQDG_FUZZ_SECONDS, starting from the seeds, new inputs kept in the
#    build tree and crash inputs written there as crash-*.
#  * otherwise (gcc, ci and asan presets): the same targets with replay_main.cpp, which runs the
#    seed corpus once, so it is replayed under every compiler and sanitizer of the suite.
find_package(nlohmann_json 3 REQUIRED)

set(LQDG_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs in ctest (fuzz preset)")
set(candump_src ${PROJECT_SOURCE_DIR}/src/candump_decode.cpp)

function(lqdg_fuzz_target name corpus)
  if(LQDG_BUILD_FUZZ)
    add_executable(${name} ${name}.cpp ${ARGN})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/${name}.work)
    add_test(NAME ${name}
             COMMAND bash -c "mkdir -p '${work}/corpus' && exec \"$0\" \"$@\""
                     $<TARGET_FILE:${name}> -max_total_time=${LQDG_FUZZ_SECONDS} -seed=1
                     -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
                     -artifact_prefix=${work}/ ${work}/corpus
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set_tests_properties(${name} PROPERTIES LABELS "fuzz"
                         TIMEOUT 600)
  else()
    add_executable(${name}_replay ${name}.cpp replay_main.cpp ${ARGN})
    file(GLOB seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}/*)
    add_test(NAME ${name}_replay COMMAND ${name}_replay ${seeds})
    set_tests_properties(${name}_replay PROPERTIES LABELS "fuzz;can")
    set(name ${name}_replay)
  endif()
  target_link_libraries(${name} PRIVATE lqdg::core nlohmann_json::nlohmann_json lqdg_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/include)
endfunction()

lqdg_fuzz_target(fuzz_dronecan_rx dronecan_rx)
lqdg_fuzz_target(fuzz_candump candump ${candump_src})

# The command decoder and verifier (src/command_auth.cpp) with the files it needs; the fuzz
# preset builds nothing else, so the generated LCM headers and libsodium are found here.
set(command_src ${PROJECT_SOURCE_DIR}/src/command_auth.cpp ${PROJECT_SOURCE_DIR}/src/text_file.cpp
    ${PROJECT_SOURCE_DIR}/src/text_format.cpp)
if(LQDG_BUILD_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/lcm ${PROJECT_BINARY_DIR}/lcm)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LQDG_SODIUM REQUIRED IMPORTED_TARGET GLOBAL libsodium)
  set(command_target fuzz_command)
else()
  set(command_target fuzz_command_replay)
endif()
lqdg_fuzz_target(fuzz_command command ${command_src})
target_link_libraries(${command_target} PRIVATE lqdg::lcm_types PkgConfig::LQDG_SODIUM)
