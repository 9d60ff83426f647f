// A reference file of tests/data/ (each made by a script in tools/python/ from an independent
// implementation), parsed as JSON. Test-only code.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace lqdg::test {

/// tests/data/<file> parsed as Json (nlohmann::ordered_json keeps the file's key order);
/// throws (failing the test that asked) if it cannot be read or is not JSON. Callers keep the
/// result in a function-local static: each file is parsed once.
template <typename Json = nlohmann::json>
Json test_data_json(const std::string& file) {
  std::ifstream in(std::string(LQDG_TEST_DATA_DIR) + "/" + file);
  if (!in) throw std::runtime_error("cannot open tests/data/" + file);
  return Json::parse(in);
}

}  // namespace lqdg::test
