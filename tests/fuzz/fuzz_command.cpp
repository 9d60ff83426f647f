// libFuzzer target: the firmware's command decoder and verifier (src/command_auth.cpp) on
// arbitrary datagrams, and the answer decoder lqdg-cmd runs on whatever arrives on
// LQDG_COMMAND_ACK. Seeds: tests/fuzz/corpus/command (tools/python/make_command_vectors.py:
// every kind of command, signed with the reference key below, plus a truncated and an
// unsigned one).
//
// Checked: no crash, no unbounded memory; a verdict is accepted only with a MAC right under
// the key, a fresh counter, a time in the window and fields in range; the same bytes twice
// are never accepted twice; the detail stays within 200 bytes; quick_refusal() (what the reader
// refuses a flood with) gives check()'s reason or lets the datagram through to it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "lqdg/host/command_auth.hpp"

namespace {

lqdg::host::VerifierSettings settings() {
  lqdg::host::VerifierSettings s;
  lqdg::host::CommandKey k;
  k.id = 7;  // the reference key of tests/data/command_vectors.json: bytes 0x40..0x5f
  for (std::size_t i = 0; i < k.secret.size(); ++i) k.secret[i] = static_cast<std::uint8_t>(0x40 + i);
  s.keys = {k};
  s.time_window_s = 2.0;
  s.angle_limit_rad = {0.5236, 0.5236, 3.1416};
  s.start_wall_us = 0;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* in, std::size_t size) {
  using lqdg::host::CommandOutcome;
  // The seeds were signed at 1.7e15 µs; the board's clock is put next to them.
  constexpr std::int64_t kNow = 1'700'000'000'000'000;
  static lqdg::host::CommandVerifier v(settings());
  // The reader's cheap refusal agrees with the full check: the same reason when it refuses,
  // none of its reasons when it lets a datagram through.
  const CommandOutcome quick = v.quick_refusal(in, size);
  for (int pass = 0; pass < 2; ++pass) {
    const lqdg::host::Verdict r = v.check(in, size, kNow, true);
    if (quick != CommandOutcome::applied && r.outcome != quick) std::abort();
    if (quick == CommandOutcome::applied &&
        (r.outcome == CommandOutcome::oversized || r.outcome == CommandOutcome::undecodable ||
         r.outcome == CommandOutcome::no_mac || r.outcome == CommandOutcome::no_key ||
         r.outcome == CommandOutcome::unknown_key)) {
      std::abort();
    }
    if (r.detail.size() > 200) std::abort();
    if (!r.ok()) continue;
    if (pass == 1) std::abort();  // the same bytes accepted twice: a replay got through
    const auto& f = r.cmd.f;
    if (!r.decoded || !r.key_known || r.cmd.mac_size != lqdg::host::kCommandMacBytes) std::abort();
    if (!lqdg::host::command_mac_ok(f, "LQDG_COMMAND", v.settings().keys[0], r.cmd.mac.data(),
                                    r.cmd.mac_size)) {
      std::abort();
    }
    if (std::abs(static_cast<double>(f.utime - kNow)) > 2.0e6) std::abort();
    if (r.update.set_setpoint) {
      for (std::size_t a = 0; a < 3; ++a) {
        if (!(std::abs(r.update.setpoint[a]) <= v.settings().angle_limit_rad[a])) std::abort();
      }
    }
  }
  // The guard is bounded whatever comes.
  if (v.guard().size() > lqdg::host::ReplayGuard::kCapacity) std::abort();
  lqdg::host::WireAck a;
  if (lqdg::host::decode_ack(in, size, a) && a.a.detail.size() >= lqdg::host::kMaxAckBytes) {
    std::abort();
  }
  return 0;
}
