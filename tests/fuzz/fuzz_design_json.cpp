// libFuzzer target: lqdg-design's problem reader (src/design_json.cpp: parse_design_input, the
// JSON a user pipes into `lqdg-design solve` / `gamma`) on arbitrary bytes. Seeds:
// tests/fuzz/corpus/design_json (the CLI tests' problems; tools/python/make_fuzz_corpus.py).
//
// Checked (a failed check aborts, which libFuzzer reports as a crash): a refusal has a message,
// bounded in length, that the output layer can write as JSON; an accepted problem is within the
// storage bounds and finite, and writes back (input_to_json, to_text) to a text that reads
// again as the same problem, exactly.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "lqdg/host/design_json.hpp"

namespace dj = lqdg::host::design_json;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const lqdg::host::Result<dj::DesignInput> r = dj::parse_design_input(text);
  if (!r) {
    check(!r.message().empty() && r.message().size() <= 4096);
    (void)dj::to_text(dj::error_to_json(lqdg::Status::invalid_input, r.message()));
    return 0;
  }
  const dj::DynProblem& p = r->problem;
  check(p.A.rows() >= 1 && p.A.rows() <= lqdg::kMaxStates && p.A.rows() == p.A.cols());
  check(p.B.rows() == p.A.rows() && p.B.cols() >= 1 && p.B.cols() <= lqdg::kMaxInputs);
  check(p.E.cols() <= lqdg::kMaxDisturbances);
  check(p.A.allFinite() && p.B.allFinite() && p.Q.allFinite() && p.R.allFinite());
  check(!r->dt || (std::isfinite(*r->dt) && *r->dt > 0.0));
  const std::string written = dj::to_text(dj::input_to_json(*r));
  const lqdg::host::Result<dj::DesignInput> again = dj::parse_design_input(written);
  check(again.ok());
  check(dj::to_text(dj::input_to_json(*again)) == written);
  return 0;
}
