# control/: one file and one executable per module: the controllers, the mixer and the control
# loop (label loop; test_loop_linear against tests/data/loop_reference.json from
# tools/python/make_loop_reference.py). test_no_heap (no label) checks that the design and
# the loop allocate nothing; it compiles the solvers with Eigen's malloc assertion and
# replaces the global operator new, so it has to be an executable of its own. Bryson's rule,
# which makes the controllers' weights: design/test_bryson.cpp.
lqdg_add_test(test_no_heap SOURCES test_no_heap.cpp LIBS lqdg::design_instances)
lqdg_eigen_instances(test_no_heap.cpp)
lqdg_add_test(test_mixer SOURCES test_mixer.cpp LABELS loop)
lqdg_add_test(test_controller SOURCES test_controller.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop SOURCES test_loop.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop_linear SOURCES test_loop_linear.cpp
              LIBS nlohmann_json::nlohmann_json lqdg::design_instances LABELS loop)
