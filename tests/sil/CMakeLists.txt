# sil/: the simulated rig (plant dynamics, disturbance torques, AHRS model), then scenarios,
# metrics and closed-loop flights (label sil).
lqdg_add_test(test_plant SOURCES test_plant.cpp LIBS lqdg::sil LABELS sil)
if(TARGET lqdg-sil)
  lqdg_add_test(test_sil SOURCES test_sil.cpp
                LIBS lqdg_sil_host lqdg::config lqdg::design_instances LABELS sil)
endif()
