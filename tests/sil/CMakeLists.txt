# sil/: the simulated rig, one file and one executable per module of sil/ (label sil): the
# plant dynamics (plant.hpp), the disturbance torques (disturbance.hpp), the AHRS model
# (ahrs_model.hpp), their sines and cosines (sin_cos.hpp), and that their per-step path
# allocates nothing (test_sil_no_heap.cpp; it replaces the global operator new,
# support/alloc_counter.hpp, which is why it is an executable of its own). Then scenarios,
# metrics and closed-loop flights (test_sil.cpp).
#
# One executable per module rather than one for the folder: each builds and runs on its own
# (`test_plant`), and the counting operator new stays out of the other tests.
foreach(module plant disturbance ahrs_model sin_cos sil_no_heap)
  lqdg_add_test(test_${module} SOURCES test_${module}.cpp LIBS lqdg::sil LABELS sil)
endforeach()
if(TARGET lqdg-sil)
  lqdg_add_test(test_sil SOURCES test_sil.cpp
                LIBS lqdg_sil_host lqdg::config lqdg::design_instances LABELS sil)
  # lqdg-sweep's library: determinism across threads, shards merged = one run, the statistics.
  lqdg_add_test(test_sweep SOURCES test_sweep.cpp
                LIBS lqdg_sil_host lqdg::config lqdg::design_instances LABELS sil)
endif()
# The 1,000-draw sweep of docs/robustness.md (sweep_long.sh; label long, several minutes on two
# cores): not in CI. cmake --preset ci -DLQDG_LONG_TESTS=ON && ctest --preset ci -L long
option(LQDG_LONG_TESTS "register the long tests (label long): the 1,000-draw sweep" OFF)
if(LQDG_LONG_TESTS AND TARGET lqdg-sweep)
  add_test(NAME sweep_long
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_long.sh $<TARGET_FILE:lqdg-sweep>
                   ${CMAKE_CURRENT_BINARY_DIR}/sweep_long)
  set_tests_properties(sweep_long PROPERTIES LABELS "long;sil" TIMEOUT 3600)
endif()
