# design/: the Riccati solvers and structure checks against scipy / SLICOT
# (tests/data/riccati_reference.json, tools/python/make_riccati_reference.py).
lqdg_add_test(test_riccati SOURCES test_riccati.cpp
              LIBS nlohmann_json::nlohmann_json lqdg::design_instances)
