# control/: controllers, mixer and the control loop (label loop), and the no-heap check of the
# design and the loop.
# test_no_heap instantiates the double solvers itself (under Eigen's malloc guard).
lqdg_add_test(test_no_heap SOURCES test_no_heap.cpp LIBS lqdg::design_instances)
lqdg_eigen_instances(test_no_heap.cpp)
lqdg_add_test(test_mixer SOURCES test_mixer.cpp LABELS loop)
lqdg_add_test(test_controller SOURCES test_controller.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop SOURCES test_loop.cpp LIBS lqdg::design_instances LABELS loop)
lqdg_add_test(test_loop_linear SOURCES test_loop_linear.cpp
              LIBS nlohmann_json::nlohmann_json lqdg::design_instances LABELS loop)
