# config/: the schema's validate() and the TOML loader of src/.
lqdg_add_test(test_config SOURCES test_config.cpp LIBS lqdg::config)
