# design/: one file and one executable per module of include/lqdg/design/: riccati (the solvers
# against scipy / SLICOT, tests/data/riccati_reference.json from
# tools/python/make_riccati_reference.py), structure (the existence checks, as the solvers
# report them), axis_design, expm and bryson. The solvers come compiled from
# lqdg::design_instances (design/instances.hpp), so each unit here stays small.
#
# One executable per module, as in control/: the labels are per executable (gtest_discover_tests)
# and Bryson's rule keeps the label loop it had beside the controllers; each module builds and
# runs on its own (`test_riccati`). The no-allocation check of the solvers is in
# control/test_no_heap.cpp (it compiles them with Eigen's malloc assertion, so it must stay an
# executable of its own).
foreach(module riccati axis_design expm)  # JSON: support/riccati_reference.hpp, expm_reference
  lqdg_add_test(test_${module} SOURCES test_${module}.cpp
                LIBS nlohmann_json::nlohmann_json lqdg::design_instances)
endforeach()
foreach(module structure)
  lqdg_add_test(test_${module} SOURCES test_${module}.cpp LIBS lqdg::design_instances)
endforeach()
lqdg_add_test(test_bryson SOURCES test_bryson.cpp LABELS loop)
