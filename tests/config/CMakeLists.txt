# config/: the schema's validate() (core only). The TOML loader is tested in host/.
lqdg_add_test(test_validate SOURCES test_validate.cpp)
