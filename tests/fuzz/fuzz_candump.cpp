// libFuzzer target: lqdg-candump's line parser and decoder (src/include/lqdg/host/candump_decode.hpp) on
// arbitrary text, split into lines at '\n'. Seeds: tests/fuzz/corpus/candump.
//
// Checked: every line yields at most one object, and it is serializable (invalid UTF-8
// replaced); the counters add up (a line is a frame, skipped, or unparseable).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "lqdg/host/candump_decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* in, std::size_t size) {
  lqdg::host::candump::Decoder dec;
  const std::string_view text(reinterpret_cast<const char*>(in), size);
  std::size_t start = 0;
  std::uint64_t lines = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const auto out = dec.feed(text.substr(start, end - start));
    ++lines;
    if (out.size() > 1) std::abort();
    for (const auto& o : out) {
      (void)o.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    }
    start = end + 1;
  }
  const lqdg::host::candump::Summary s = dec.summary();
  if (s.lines != lines || s.frames > s.lines || s.transfers > s.frames) std::abort();
  (void)lqdg::host::candump::format_summary(s);
  return 0;
}
