# Fuzz targets (libFuzzer entry point LLVMFuzzerTestOneInput) over the inputs a program reads
# from outside: the DroneCAN receive path, lqdg-candump's reader, lqdg-design's JSON problem
# reader, the TOML readers (rig configuration and SIL scenario) and the firmware's operator
# command decoder and verifier, with committed seed corpora in corpus/
# (tools/python/make_fuzz_corpus.py, tools/python/make_command_vectors.py). Each target
# compiles the sources it needs itself: the fuzz preset builds nothing else (the top-level
# CMakeLists stops before src/).
#
#  * LQDG_BUILD_FUZZ=ON (the `fuzz` preset, clang-14): real libFuzzer binaries under ASan+UBSan;
#    ctest runs each for LQDG_FUZZ_SECONDS, starting from the seeds, new inputs kept in the
#    build tree and crash inputs written there as crash-*.
#  * otherwise (gcc, ci and asan presets): the same targets with replay_main.cpp, which runs the
#    seed corpus once, so it is replayed under every compiler and sanitizer of the suite.
find_package(nlohmann_json 3 REQUIRED)

# 20 s each: the five targets run two at a time on CI's two cores, 60 s of wall time in all.
set(LQDG_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in ctest (fuzz preset)")
set(src ${PROJECT_SOURCE_DIR}/src)
set(candump_src ${src}/candump_decode.cpp)
# The JSON reader without the solvers (design_json_solve.cpp): only the problem check is
# instantiated (design_reader_instances.cpp), not the Riccati solvers.
set(design_json_src ${src}/design_json.cpp ${src}/text_format.cpp design_reader_instances.cpp)
# The config loader and the scenario loader over the strict reader; toml++ header-only, so it is
# instrumented and fuzzed too (Debian's shared library is not).
set(toml_src ${src}/config_toml.cpp ${src}/toml_reader.cpp ${src}/text_file.cpp
    ${src}/text_format.cpp ${src}/install_paths.cpp ${src}/excitation.cpp
    ${PROJECT_SOURCE_DIR}/sil/scenario.cpp)

# lqdg_fuzz_target(<name> <corpus> <extra sources...>): <name>.cpp over the seeds in
# corpus/<corpus>, with the libFuzzer dictionary <corpus>.dict when there is one.
function(lqdg_fuzz_target name corpus)
  set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${corpus}.dict)
  if(LQDG_BUILD_FUZZ)
    add_executable(${name} ${name}.cpp ${ARGN})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined
                           -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/${name}.work)
    set(dict_arg)
    if(EXISTS ${dict})
      set(dict_arg -dict=${dict})
    endif()
    add_test(NAME ${name}
             COMMAND bash -c "mkdir -p '${work}/corpus' && exec \"$0\" \"$@\""
                     $<TARGET_FILE:${name}> -max_total_time=${LQDG_FUZZ_SECONDS} -seed=1
                     -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 ${dict_arg}
                     -artifact_prefix=${work}/ ${work}/corpus
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set_tests_properties(${name} PROPERTIES LABELS "fuzz"
                         TIMEOUT 600)
  else()
    add_executable(${name}_replay ${name}.cpp replay_main.cpp ${ARGN})
    file(GLOB seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus}/*)
    add_test(NAME ${name}_replay COMMAND ${name}_replay ${seeds})
    set(labels fuzz)
    if(corpus MATCHES "^(dronecan_rx|candump)$")
      list(APPEND labels can)
    endif()
    set_tests_properties(${name}_replay PROPERTIES LABELS "${labels}")
    set(name ${name}_replay)
  endif()
  target_link_libraries(${name} PRIVATE lqdg::core nlohmann_json::nlohmann_json lqdg_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/include
                             ${PROJECT_SOURCE_DIR})
  set(LQDG_FUZZ_LAST ${name} PARENT_SCOPE)
endfunction()

lqdg_fuzz_target(fuzz_dronecan_rx dronecan_rx)
lqdg_fuzz_target(fuzz_candump candump ${candump_src})
lqdg_fuzz_target(fuzz_design_json design_json ${design_json_src})
# it instantiates the problem check's Eigen code: GCC's false positives, as in src/
lqdg_eigen_instances(design_reader_instances.cpp)
lqdg_fuzz_target(fuzz_toml toml ${toml_src})
target_compile_definitions(${LQDG_FUZZ_LAST} PRIVATE TOML_HEADER_ONLY=1
  LQDG_INSTALL_SYSCONFDIR="/etc" LQDG_INSTALL_DATADIR="/usr/share")
target_compile_options(${LQDG_FUZZ_LAST} PRIVATE
  -include ${CMAKE_CURRENT_SOURCE_DIR}/toml_as_shipped.h)

# The command decoder and verifier (src/command_auth.cpp) with the files it needs; the fuzz
# preset builds nothing else, so the generated LCM headers and libsodium are found here.
set(command_src ${src}/command_auth.cpp ${src}/text_file.cpp ${src}/text_format.cpp)
if(LQDG_BUILD_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/lcm ${PROJECT_BINARY_DIR}/lcm)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LQDG_SODIUM REQUIRED IMPORTED_TARGET GLOBAL libsodium)
endif()
lqdg_fuzz_target(fuzz_command command ${command_src})
target_link_libraries(${LQDG_FUZZ_LAST} PRIVATE lqdg::lcm_types PkgConfig::LQDG_SODIUM)
