// The receiver (include/lqdg/dronecan/receiver.hpp): corruption (every single-bit flip of the
// reference transfers, truncated, reordered, duplicated and interleaved transfers), the
// eviction of its tables, the transfer-ID timeout, every rejection reason, random frames, and
// monitor mode (lqdg-candump's). The reference transfers: tests/data/dronecan_vectors.json
// (tools/python/make_dronecan_vectors.py, the PyPI `dronecan` package).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "support/dronecan_frames.hpp"
#include "support/dronecan_vectors.hpp"
#include "support/peak_rss.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)

/// Everything a receiver counted adds up to the frames it was given.
template <typename Rx>
std::uint64_t accounted(const Rx& rx, std::uint64_t incomplete) {
  std::uint64_t n = rx.counters().transfers + incomplete;
  for (const std::uint32_t c : rx.counters().rejected) n += c;
  return n;
}

// ---------------------------------------------------------------------------------------------
// corruption: bit flips, truncation, reordering, duplication, interleaving

TEST(DroneCanCorruption, EverySingleBitFlipIsDetectedOrHarmless) {
  // Every bit of every frame's data and CAN ID, one at a time, for 60 transfers of 3 frames or
  // more (15 of each type). Outcomes: nothing delivered (the transport refused it), delivered but
  // refused by the decoder (wrong length for the type), or delivered with the same value (priority
  // bits are not part of a transfer's identity). The one flip DroneCAN cannot detect: the
  // end-of-transfer bit of a first frame makes it a 7-byte single-frame transfer, which has no CRC;
  // that decodes only for a type with no fixed length, here RawCommand (which the controller sends,
  // never receives). It is counted, and must be exactly that flip.
  std::size_t checked = 0, refused = 0, codec_refused = 0, harmless = 0, undetectable = 0;
  std::size_t raw_checked = 0;
  std::map<std::string, std::size_t> per_type;
  for (const json& v : transfers()) {
    const auto frames = frames_of(v);
    std::size_t& n = per_type[v["type"].get<std::string>()];
    if (frames.size() < 3 || n >= 15) continue;  // 15 of each multi-frame type
    ++n;
    ++checked;
    const bool raw = v["type"] == kRaw;
    raw_checked += raw ? 1U : 0U;
    const std::uint8_t local =
        v["kind"] == "message" ? std::uint8_t{0} : v["destination"].get<std::uint8_t>();
    auto clean_rx = all_types_receiver(local);
    const auto clean = feed(clean_rx, frames);
    ASSERT_EQ(clean.size(), 1U);
    const auto clean_value = reserialize(as_transfer(clean[0]));
    ASSERT_TRUE(clean_value.has_value());
    for (std::size_t fi = 0; fi < frames.size(); ++fi) {
      const std::size_t data_bits = frames[fi].len * 8U;
      for (std::size_t b = 0; b < data_bits + 29U; ++b) {  // data bits, then the CAN ID's
        auto bad = frames;
        if (b < data_bits) {
          bad[fi].data[b / 8] = static_cast<std::uint8_t>(bad[fi].data[b / 8] ^ (0x80U >> (b % 8)));
        } else {
          bad[fi].id ^= 1U << (b - data_bits);
        }
        auto rx = all_types_receiver(local);
        const auto got = feed(rx, bad);
        ASSERT_LE(got.size(), 1U);
        if (got.empty()) {
          ++refused;
          continue;
        }
        const auto value = reserialize(as_transfer(got[0]));
        if (!value) {
          ++codec_refused;
        } else if (*value == *clean_value && got[0].meta.source == clean[0].meta.source &&
                   got[0].meta.data_type_id == clean[0].meta.data_type_id &&
                   got[0].meta.kind == clean[0].meta.kind &&
                   got[0].meta.transfer_id == clean[0].meta.transfer_id) {
          ++harmless;
          EXPECT_GE(b, data_bits + 24U) << "only priority bits may change unnoticed";
        } else {
          ++undetectable;
          EXPECT_TRUE(raw && fi == 0 && b == 57) << v["type"] << " frame " << fi << " bit " << b;
        }
      }
    }
  }
  std::printf(
      "bit flips: %zu refused, %zu refused by the decoder, %zu harmless, %zu undetectable\n",
      refused, codec_refused, harmless, undetectable);
  EXPECT_EQ(checked, 60U);
  EXPECT_GT(refused, 10000U);
  EXPECT_GT(codec_refused, 0U);
  EXPECT_GT(harmless, 0U);
  EXPECT_EQ(undetectable, raw_checked);
}

/// A few multi-frame transfers made by our (reference-checked) encoder.
std::vector<dc::CanFrame> esc_status_frames(std::uint8_t node, std::uint8_t tid, std::uint8_t index,
                                            std::int32_t rpm) {
  dc::EscStatusMessage st{100, 24.0F, 3.5F, 310.0F, rpm, 40, index};
  dc::TransferMeta m{};
  m.priority = 16;
  m.source = node;
  m.transfer_id = tid;
  std::array<dc::CanFrame, 4> out{};
  const std::size_t n = dc::encode_frames(st, m, out);
  return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(DroneCanCorruption, TruncatedReorderedAndDuplicatedTransfers) {
  const auto f = esc_status_frames(20, 4, 1, 5000);
  ASSERT_EQ(f.size(), 3U);
  using Rx = dc::Receiver<4, 96, 4>;
  auto make = [] {
    Rx rx;
    EXPECT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
    return rx;
  };
  {  // last frame missing, then the next transfer: the first one never completes
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[1]}).empty());
    EXPECT_EQ(rx.transfers_in_flight(), 1U);
    const auto g = esc_status_frames(20, 5, 1, 5001);
    EXPECT_EQ(feed(rx, g).size(), 1U);
    EXPECT_EQ(rx.counters().abandoned, 1U);
  }
  {  // middle frame missing: toggle error, transfer dropped, end frame has no transfer
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
    EXPECT_EQ(rx.transfers_in_flight(), 0U);
  }
  {  // first frame missing
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[1], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
  }
  {  // reordered
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[2], f[1]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 1U);
    Rx rx2 = make();
    EXPECT_TRUE(feed(rx2, {f[1], f[0], f[2]}).empty());
  }
  {  // a repeated middle frame is a toggle error: the transfer is dropped, never mis-assembled
    Rx rx = make();
    EXPECT_TRUE(feed(rx, {f[0], f[1], f[1], f[2]}).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::toggle_error), 1U);
  }
  {  // a repeated first frame restarts the same transfer: delivered once, correct
    Rx rx = make();
    const auto d = feed(rx, {f[0], f[0], f[1], f[2]});
    ASSERT_EQ(d.size(), 1U);
    dc::EscStatusMessage m{};
    ASSERT_EQ(dc::decode_transfer(as_transfer(d[0]), m), dc::DecodeStatus::ok);
    EXPECT_EQ(m.rpm, 5000);
  }
  {  // the whole transfer twice: delivered once; again after the 2 s TID timeout
    Rx rx = make();
    EXPECT_EQ(feed(rx, f, 0).size(), 1U);
    EXPECT_TRUE(feed(rx, f, 100'000).empty());
    EXPECT_EQ(rx.counters().count(dc::RxError::unexpected_tid), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
    EXPECT_TRUE(feed(rx, f, 1'999'000).empty());  // less than 2 s after the last frame used
    EXPECT_EQ(feed(rx, f, 4'200'000).size(), 1U);
  }
  {  // a frame of another transfer (other TID) inside one: refused, the transfer goes on
    Rx rx = make();
    const auto g = esc_status_frames(20, 9, 1, 7);
    EXPECT_EQ(feed(rx, {f[0], g[1], f[1], f[2]}).size(), 1U);
    EXPECT_EQ(rx.counters().count(dc::RxError::unexpected_tid), 1U);
  }
}

TEST(DroneCanCorruption, InterleavedTransfersFromSeveralNodes) {
  // four ESCs, the AHRS and NodeStatus singles, frame by frame round robin
  std::vector<std::vector<dc::CanFrame>> streams;
  for (std::uint8_t e = 0; e < 4; ++e) {
    streams.push_back(esc_status_frames(static_cast<std::uint8_t>(20 + e), e, e, 1000 * (e + 1)));
  }
  streams.push_back(NotesFrames::solution());
  streams.push_back(NotesFrames::node_status());
  const auto ns2 = esc_status_frames(30, 2, 3, -1);  // a fifth ESC claiming index 3
  streams.push_back(ns2);
  std::vector<dc::CanFrame> mixed;
  for (std::size_t i = 0; i < 5; ++i) {
    for (const auto& s : streams) {
      if (i < s.size()) mixed.push_back(s[i]);
    }
  }
  auto rx = all_types_receiver(1);
  const auto d = feed(rx, mixed);
  ASSERT_EQ(d.size(), streams.size());
  int escs = 0;
  for (const Delivered& x : d) {
    if (x.meta.data_type_id == dc::EscStatusMessage::kType.id) {
      dc::EscStatusMessage m{};
      ASSERT_EQ(dc::decode_transfer(as_transfer(x), m), dc::DecodeStatus::ok);
      if (x.meta.source == 30) {
        EXPECT_EQ(m.rpm, -1);
      } else {
        EXPECT_EQ(m.rpm, 1000 * (x.meta.source - 20 + 1));
        EXPECT_EQ(m.esc_index, x.meta.source - 20);
      }
      ++escs;
    }
  }
  EXPECT_EQ(escs, 5);
  EXPECT_EQ(rx.counters().rejected, (std::array<std::uint32_t, dc::kRxErrorCount>{}));
}

// ---------------------------------------------------------------------------------------------
// receiver tables, timeouts, every rejection reason, monitor mode

TEST(DroneCanReceiver, OldestTransferInFlightIsEvictedWhenTheTableIsFull) {
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  std::vector<std::vector<dc::CanFrame>> s;
  for (std::uint8_t n = 1; n <= 5; ++n) s.push_back(esc_status_frames(n, 0, 0, n));
  std::uint64_t t = 100;
  for (const auto& x : s) EXPECT_EQ(rx.accept(t++, x[0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.counters().evicted, 1U);
  EXPECT_EQ(rx.transfers_in_flight(), 4U);
  int done = 0;
  for (std::size_t k = 1; k < 3; ++k) {
    for (const auto& x : s) done += rx.accept(t++, x[k]).status == dc::RxStatus::complete ? 1 : 0;
  }
  EXPECT_EQ(done, 4);  // node 1's transfer, the oldest, was the one lost
  EXPECT_EQ(rx.counters().count(dc::RxError::missed_start), 2U);
  EXPECT_EQ(accounted(rx, 5U + 4U), rx.counters().frames);

  // an idle session goes before a transfer in flight
  dc::Receiver<2, 96, 4> r2;
  ASSERT_TRUE(r2.subscribe(dc::EscStatusMessage::kType));
  ASSERT_TRUE(r2.subscribe(dc::NodeStatus::kType));
  EXPECT_EQ(r2.accept(1, NotesFrames::node_status()[0]).status, dc::RxStatus::complete);
  EXPECT_EQ(r2.accept(2, s[0][0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(r2.accept(3, s[1][0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(r2.counters().sessions_evicted, 1U);
  EXPECT_EQ(r2.counters().evicted, 0U);
  EXPECT_EQ(feed(r2, {s[0][1], s[0][2], s[1][1], s[1][2]}).size(), 2U);
}

TEST(DroneCanReceiver, TransferIdTimeout) {
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  const auto f = esc_status_frames(20, 1, 0, 1);
  EXPECT_EQ(rx.accept(0, f[0]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.accept(1'000'000, f[1]).status, dc::RxStatus::incomplete);
  // 2 s after the first frame the transfer is abandoned, though a frame came 1 s ago
  EXPECT_EQ(rx.accept(2'000'001, f[2]).error, dc::RxError::missed_start);
  EXPECT_EQ(rx.counters().timed_out, 1U);
  // expire() frees sessions without a frame
  EXPECT_EQ(rx.accept(3'000'000, f[0]).status, dc::RxStatus::incomplete);
  rx.expire(4'000'000);
  EXPECT_EQ(rx.sessions_in_use(), 1U);
  rx.expire(5'000'001);
  EXPECT_EQ(rx.sessions_in_use(), 0U);
  EXPECT_EQ(rx.counters().timed_out, 2U);
  // a clock that goes back is not a timeout
  EXPECT_EQ(feed(rx, f, 9'000'000).size(), 1U);
  EXPECT_EQ(rx.accept(8'000'000, esc_status_frames(20, 2, 0, 1)[0]).status,
            dc::RxStatus::incomplete);
}

TEST(DroneCanReceiver, EveryRejectionReasonIsCounted) {
  dc::Receiver<4, 96, 4> rx(10);
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  ASSERT_TRUE(rx.subscribe(dc::RawCommand::kType));
  ASSERT_TRUE(rx.subscribe(dc::AhrsSolution::kType, 42));  // only from node 42
  ASSERT_TRUE(rx.subscribe(dc::GetNodeInfoRequest::kType));
  EXPECT_FALSE(rx.subscribe(dc::NodeStatus::kType));  // table full
  dc::Receiver<4, 32, 4> small;
  EXPECT_FALSE(small.subscribe(dc::AhrsSolution::kType));  // 83 bytes do not fit 32
  EXPECT_FALSE(rx.subscribe(dc::RawCommand::kType));       // twice

  auto expect = [&](dc::RxError e, std::uint32_t id, const Bytes& data) {
    const dc::RxResult r = rx.accept(1, id, data.data(), data.size());
    EXPECT_EQ(r.status, dc::RxStatus::rejected);
    EXPECT_EQ(r.error, e) << dc::to_string(r.error) << " for " << std::hex << id;
  };
  const auto st = esc_status_frames(20, 0, 0, 0);
  const Bytes d0(st[0].data.begin(), st[0].data.begin() + st[0].len);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes{});
  EXPECT_EQ(rx.accept(1, st[0].id, nullptr, 3).error, dc::RxError::malformed_frame);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes(9, 0xC0));
  dc::CanFrame fd = st[0];
  fd.len = 12;  // a CAN FD length: refused, and nothing beyond data[7] is read
  EXPECT_EQ(rx.accept(1, fd).error, dc::RxError::malformed_frame);
  expect(dc::RxError::malformed_frame, st[0].id | dc::kCanRtrFlag, d0);
  expect(dc::RxError::malformed_frame, st[0].id | dc::kCanErrFlag, d0);
  expect(dc::RxError::malformed_frame, st[0].id, Bytes{0x01, 0x02, 0x80});  // short first frame
  expect(dc::RxError::unknown_type, (20U << 24) | (1234U << 8) | 20U, Bytes{0xC0});
  expect(dc::RxError::wrong_source, (20U << 24) | (1034U << 8) | 10U, Bytes{0xC0});      // our ID
  expect(dc::RxError::wrong_source, (20U << 24) | (7U << 10) | (2U << 8), Bytes{0xC0});  // anon
  expect(dc::RxError::wrong_source, (20U << 24) | (1000U << 8) | 41U, Bytes{0xC0});      // not 42
  dc::TransferMeta req{};
  req.kind = dc::TransferKind::request;
  req.data_type_id = 1;
  req.source = 127;
  req.destination = 11;
  expect(dc::RxError::not_for_us, dc::make_can_id(req), Bytes{0xC0});
  req.destination = 10;
  req.source = 0;
  expect(dc::RxError::malformed_frame, dc::make_can_id(req), Bytes{0xC0});
  req.source = 127;
  expect(dc::RxError::toggle_error, dc::make_can_id(req), Bytes{0xE0});    // single frame, toggle 1
  expect(dc::RxError::too_long, dc::make_can_id(req), Bytes{0x00, 0xC0});  // request is empty
  const std::uint8_t single = 0xC1;
  EXPECT_EQ(rx.accept(1, dc::make_can_id(req), &single, 1).status, dc::RxStatus::complete);
  EXPECT_EQ(rx.accept(1, dc::make_can_id(req), &single, 1).error, dc::RxError::unexpected_tid);
  expect(dc::RxError::missed_start, st[1].id, Bytes(st[1].data.begin(), st[1].data.end()));
  // CRC: flip a payload bit of the last frame
  auto bad = st;
  bad[2].data[0] ^= 0x01;
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_EQ(rx.accept(2, bad[i]).status, dc::RxStatus::incomplete);
  EXPECT_EQ(rx.accept(2, bad[2]).error, dc::RxError::bad_crc);
  // too long: 36 bytes of RawCommand (20 commands fill 35), with a correct CRC
  std::array<dc::CanFrame, 8> big{};
  dc::TransferMeta m{};
  m.source = 30;
  m.data_type_id = dc::RawCommand::kType.id;
  const Bytes payload(36, 0x11);
  const std::size_t n2 =
      dc::encode_transfer(m, dc::RawCommand::kType.crc_seed, payload, std::span(big));
  ASSERT_EQ(n2, 6U);  // ceil(38 / 7)
  dc::RxResult last{};
  for (std::size_t i = 0; i < n2; ++i) last = rx.accept(3, big[i]);
  EXPECT_EQ(last.error, dc::RxError::too_long);
  // with 35 bytes it goes through
  m.transfer_id = 1;
  const std::size_t n3 =
      dc::encode_transfer(m, dc::RawCommand::kType.crc_seed, Bytes(35, 0x11), std::span(big));
  ASSERT_EQ(n3, 6U);
  std::vector<dc::CanFrame> ok(big.begin(), big.begin() + static_cast<std::ptrdiff_t>(n3));
  EXPECT_EQ(feed(rx, ok).size(), 1U);

  for (std::size_t e = 1; e < dc::kRxErrorCount; ++e) {
    EXPECT_GT(rx.counters().rejected[e], 0U) << dc::kRxErrorNames[e];
  }
}

TEST(DroneCanReceiver, RandomFramesAreAllAccountedFor) {
  // a poor man's fuzzer: random IDs near the subscribed ones, random tails and lengths
  auto rx = all_types_receiver(10);
  std::mt19937 rng(12345);
  std::uint64_t incomplete = 0;
  const std::array<std::uint32_t, 5> ids{0x1404060A, 0x14040A14, 0x1403E80A, 0x1401550A,
                                         0x1E018A7F};
  for (int i = 0; i < 60000; ++i) {
    std::uint32_t id = ids[rng() % ids.size()];
    if (rng() % 4 == 0) id ^= 1U << (rng() % 32);
    if (rng() % 8 == 0) id = static_cast<std::uint32_t>(rng());
    const std::size_t len = rng() % 10;  // 9 is invalid
    Bytes data(len);                     // exactly sized
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    if (len > 0 && rng() % 2 == 0) {
      data[len - 1] = static_cast<std::uint8_t>((data[len - 1] & 0xE0U) | (rng() % 3));
    }
    const dc::RxResult r = rx.accept(static_cast<std::uint64_t>(i) * 50, id, data.data(), len);
    if (r.status == dc::RxStatus::incomplete) ++incomplete;
    if (r.status == dc::RxStatus::complete) {
      ASSERT_NE(rx.transfer().type, nullptr);
      EXPECT_LE(rx.transfer().payload.size(), rx.transfer().type->max_payload);
      (void)reserialize(rx.transfer());  // decoding garbage must be safe too
    }
  }
  EXPECT_EQ(accounted(rx, incomplete), rx.counters().frames);
  EXPECT_EQ(rx.counters().frames, 60000U);
}

TEST(DroneCanReceiver, MonitorTakesServicesToEveryNodeAndKeepsThemApart) {
  // GetNodeInfo requests from node 5 to nodes 20 and 21, the same TID, interleaved frame by
  // frame: a node would refuse both (not_for_us); a monitor (lqdg-candump) reassembles both.
  dc::GetNodeInfoResponse info{};
  info.set_name("org.example.a.long.enough.name");
  std::array<dc::CanFrame, 18> a{}, b{};
  dc::TransferMeta m{};
  m.source = 5;
  m.transfer_id = 7;
  m.destination = 20;
  const std::size_t na = dc::encode_frames(info, m, a);
  m.destination = 21;
  const std::size_t nb = dc::encode_frames(info, m, b);
  ASSERT_GT(na, 2U);
  ASSERT_EQ(na, nb);
  dc::Receiver<4, dc::kMaxPayload, 4> node(30);
  dc::Receiver<4, dc::kMaxPayload, 4> monitor(dc::Receiver<4, dc::kMaxPayload, 4>::Monitor{});
  ASSERT_TRUE(node.subscribe(dc::GetNodeInfoResponse::kType));
  ASSERT_TRUE(monitor.subscribe(dc::GetNodeInfoResponse::kType));
  int complete = 0;
  for (std::size_t i = 0; i < na; ++i) {
    for (const dc::CanFrame* f : {&a[i], &b[i]}) {
      EXPECT_EQ(node.accept(i, *f).error, dc::RxError::not_for_us);
      const dc::RxResult r = monitor.accept(i, *f);
      EXPECT_NE(r.status, dc::RxStatus::rejected) << dc::to_string(r.error);
      if (r.status == dc::RxStatus::complete) {
        ++complete;
        EXPECT_EQ(monitor.transfer().meta.destination, f == &a[i] ? 20 : 21);
        dc::GetNodeInfoResponse got{};
        EXPECT_EQ(dc::decode_transfer(monitor.transfer(), got), dc::DecodeStatus::ok);
      }
    }
  }
  EXPECT_EQ(complete, 2);
  // anonymous messages: a node's wrong source, a monitor's unknown type
  std::uint8_t data[1] = {0xC0};
  const std::uint32_t anon = (8U << 24) | (0x155U << 10) | (1U << 8);  // source 0
  EXPECT_EQ(node.accept(100, anon, data, 1).error, dc::RxError::wrong_source);
  EXPECT_EQ(monitor.accept(100, anon, data, 1).error, dc::RxError::unknown_type);
}

// A hostile bus for the receiver's state: half a million start frames of multi-frame transfers
// that never end, from every source node with every transfer ID, in the monitor mode that
// lqdg-candump uses (one session per type, source and destination). The receiver's tables are
// fixed by its template parameters: it evicts, it never grows.
TEST(DroneCanReceiverHostile, StartsThatNeverEndKeepMemoryFixedByTheTables) {
  using Rx = dc::Receiver<64, dc::kMaxPayload, 8>;  // lqdg-candump's receiver
  auto rx = std::make_unique<Rx>(Rx::Monitor{});
  ASSERT_TRUE(rx->subscribe(dc::EscStatusMessage::kType));
  ASSERT_TRUE(rx->subscribe(dc::AhrsSolution::kType));
  const long before = lqdg::test::peak_rss_kib();
  std::mt19937 rng(15);
  constexpr std::uint32_t kFrames = 500'000;
  std::uint8_t data[8];
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    const std::uint32_t type = (i & 1U) != 0U ? 0x040AU : 0x03E8U;  // esc.Status, ahrs.Solution
    const auto source = static_cast<std::uint32_t>(1U + rng() % 127U);
    for (std::uint8_t& b : data) b = static_cast<std::uint8_t>(rng());
    data[7] = static_cast<std::uint8_t>(0x80U | (rng() & 0x1FU));  // start, no end
    (void)rx->accept(1000U + i, 0x14000000U | (type << 8U) | source, data, sizeof data);
  }
  const long grew = lqdg::test::peak_rss_kib() - before;
  EXPECT_EQ(rx->counters().frames, kFrames);
  EXPECT_EQ(rx->counters().transfers, 0U);
  EXPECT_GT(rx->counters().evicted + rx->counters().abandoned, kFrames / 2);
  EXPECT_LT(grew, 1024) << "peak RSS grew by " << grew << " KiB";
  RecordProperty("peak_rss_growth_kib", static_cast<int>(grew));
}

}  // namespace
