// libFuzzer target: the project's TOML readers on arbitrary bytes, each input read both as a
// rig configuration (src/config_toml.cpp: load_config_string, through the strict reader
// src/toml_reader.cpp and lqdg::validate()) and as a SIL scenario (sil/scenario.cpp:
// load_scenario_string, check_scenario()). Seeds: tests/fuzz/corpus/toml (the shipped
// configurations and scenarios; tools/python/make_fuzz_corpus.py).
//
// Checked (a failed check aborts, which libFuzzer reports as a crash): a refusal has a message
// in the `file:...` format, bounded in length however long the input's keys and strings are;
// an accepted configuration passes validate() and writes back (to_toml) to a text that loads as
// the same configuration, exactly; an accepted scenario passes check_scenario().
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "lqdg/config/validate.hpp"
#include "lqdg/host/config_toml.hpp"
#include "sil/scenario.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

constexpr std::string_view kName = "fuzz.toml";

void check_refusal(const std::string& message) {
  check(message.compare(0, kName.size(), kName) == 0);
  check(message.size() <= 16384);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  const lqdg::host::Result<lqdg::RigConfig> cfg = lqdg::host::load_config_string(text, kName);
  if (!cfg) {
    check_refusal(cfg.message());
  } else {
    check(lqdg::validate(*cfg).ok);
    const lqdg::host::Result<lqdg::RigConfig> again =
        lqdg::host::load_config_string(lqdg::host::to_toml(*cfg), kName);
    check(again.ok() && *again == *cfg);
  }

  const lqdg::host::Result<lqdg::sil::Scenario> sc = lqdg::sil::load_scenario_string(text, kName);
  if (!sc) {
    check_refusal(sc.message());
  } else {
    check(lqdg::sil::check_scenario(*sc).ok());
  }
  return 0;
}
