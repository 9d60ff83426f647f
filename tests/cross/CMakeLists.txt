# cross/: the core built for another architecture computes what it computes on this host.
# core_digest.cpp runs the core in float (the Cortex-M4F / embedded configuration): the
# start-up design of every gain, 3 s of the control loop, a DroneCAN round trip, and prints
# one "name value" per line. In a cross build (the aarch64-core preset) the same program is
# built a second time for this host, from this same CMake project (ExternalProject, so both
# get exactly the project's flags), and ctest compares the two outputs: values within 1e-4
# relative (another libm, other instruction selection), DroneCAN bytes exactly.
add_executable(lqdg-core-digest core_digest.cpp)
target_link_libraries(lqdg-core-digest PRIVATE lqdg::core lqdg_warnings)
lqdg_eigen_instances(core_digest.cpp)  # it instantiates the float solvers itself
set_target_properties(lqdg-core-digest PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(CMAKE_CROSSCOMPILING)
  include(ExternalProject)
  set(host_dir ${CMAKE_BINARY_DIR}/host-digest)
  ExternalProject_Add(lqdg_host_core_digest
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${host_dir}
    CMAKE_ARGS -DLQDG_CORE_ONLY=ON -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
               -DCMAKE_CXX_FLAGS_${LQDG_BUILD_TYPE_UPPER}=${CMAKE_CXX_FLAGS_${LQDG_BUILD_TYPE_UPPER}}
               -DLQDG_WERROR=${LQDG_WERROR} -DCMAKE_CXX_COMPILER=g++
    BUILD_COMMAND ${CMAKE_COMMAND} --build ${host_dir} --target lqdg-core-digest
    INSTALL_COMMAND ""
    BUILD_ALWAYS TRUE)
  add_test(NAME cross_core_digest
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compare_digest.sh
                   ${host_dir}/bin/lqdg-core-digest $<TARGET_FILE:lqdg-core-digest>
                   ${CMAKE_CROSSCOMPILING_EMULATOR})
  set_tests_properties(cross_core_digest PROPERTIES LABELS "cross" TIMEOUT 300)
endif()
