# Compiled, OS-facing parts of lqdg (config files, later SocketCAN, LCM, RT threads).
find_package(tomlplusplus REQUIRED)

# TOML rig configuration loader: config/rig.toml -> lqdg::RigConfig (validated).
add_library(lqdg_config STATIC config_toml.cpp)
add_library(lqdg::config ALIAS lqdg_config)
target_include_directories(lqdg_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lqdg_config PUBLIC lqdg::core PRIVATE tomlplusplus::tomlplusplus lqdg_warnings)
target_compile_definitions(lqdg_config PUBLIC LQDG_DEFAULT_CONFIG="${LQDG_DEFAULT_CONFIG}")

# Explicit instantiations of the header-only design functions, compiled once per build for the
# tests and tools (include/lqdg/design_instances.hpp explains why).
add_library(lqdg_design_instances STATIC design_instances_double.cpp design_instances_float.cpp
            loop_instances.cpp)
add_library(lqdg::design_instances ALIAS lqdg_design_instances)
target_link_libraries(lqdg_design_instances PUBLIC lqdg::core PRIVATE lqdg_warnings)
