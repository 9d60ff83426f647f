// libFuzzer target: the DroneCAN receive path (transport reassembly, message decoders, AHRS
// parser, ESC tracker, node table, GetNodeInfo answers) driven by arbitrary frames.
//
// Input: a sequence of records  dt(1) id(4, little-endian) len(1) data(len & 15 bytes, cut at
// the end of the input). dt advances the clock by dt^2 * 100 us (up to 6.5 s, so the 2 s
// transfer-ID and 3 s offline timeouts are reached); len up to 15 lets lengths over 8 through,
// which must be refused without a read past the 8 data bytes a frame has. IDs carry the
// SocketCAN flags as they come. Seeds: tests/fuzz/corpus/dronecan_rx (tools/python/make_fuzz_corpus.py
// writes them from the reference frames).
//
// Checked on every frame (a failed check aborts, which libFuzzer reports as a crash): the frame
// is counted exactly once; a completed transfer fits its type; the AHRS sample that reaches the
// loop is finite; the TX queue never holds more than its capacity.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "lqdg/dronecan/node.hpp"

namespace dc = lqdg::dronecan;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

template <typename Rx>
std::uint64_t accounted(const Rx& rx, std::uint64_t kept) {
  std::uint64_t n = rx.counters().transfers + kept;
  for (const std::uint32_t r : rx.counters().rejected) n += r;
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* in, std::size_t size) {
  dc::ControllerNode<float>::Settings settings;
  settings.ahrs.node_id = 20;  // accept an AHRS at node 20 (the corpus uses it)
  for (std::size_t i = 0; i < dc::kEscCount; ++i) {
    settings.esc.node_id[i] = static_cast<std::uint8_t>(30 + i);
  }
  dc::ControllerNode<float> node(settings, 0);  // a fresh node for every input
  // a small bare receiver as well, so that the session table overflows and evicts
  dc::Receiver<2, 24, 4> small(10);
  (void)small.subscribe(dc::EscStatusMessage::kType);
  (void)small.subscribe(dc::NodeStatus::kType);
  (void)small.subscribe(dc::RawCommand::kType);

  std::uint64_t now = 1'000'000;
  std::uint64_t frames = 0, kept_small = 0;
  std::size_t p = 0;
  while (p + 6 <= size) {
    const std::uint8_t dt = in[p];
    std::uint32_t id = 0;
    std::memcpy(&id, in + p + 1, 4);
    const std::size_t len = in[p + 5] & 15U;
    p += 6;
    std::array<std::uint8_t, 16> data{};
    const std::size_t avail = size - p < len ? size - p : len;
    std::memcpy(data.data(), in + p, avail);
    p += avail;
    now += static_cast<std::uint64_t>(dt) * dt * 100U;
    ++frames;

    const dc::RxResult r = node.on_frame(now, id, data.data(), len);
    if (r.status == dc::RxStatus::complete) {
      const dc::RxTransfer& t = node.receiver().transfer();
      check(t.type != nullptr && t.payload.size() <= t.type->max_payload);
    }
    check((r.status == dc::RxStatus::rejected) == (r.error != dc::RxError::none));
    const dc::RxResult rs = small.accept(now, id, data.data(), len);
    if (rs.status == dc::RxStatus::incomplete) ++kept_small;
    check(small.counters().frames == frames);
    check(accounted(small, kept_small) == frames);

    const auto& a = node.attitude();
    for (std::size_t i = 0; a.valid && i < a.angle.size(); ++i) {
      check(std::isfinite(a.angle[i]) && std::isfinite(a.rate[i]));
    }
    (void)node.esc_status(now);
    node.poll(now);
    // the bus takes up to two frames per received one
    for (int k = 0; k < 2 && !node.tx().empty(); ++k) node.tx().pop();
    check(node.tx().size() <= node.tx().capacity());
  }
  check(node.receiver().counters().frames == frames);
  return 0;
}
