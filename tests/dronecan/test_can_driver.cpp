// The CAN driver's logic that needs no kernel: the transmit guard (retry budget, aborted
// transfers, accounting), the ESC command that replaces a stale one, the node's receive
// filters, the pressure checker the VM test relies on, and the driver's open errors on this
// host. The same driver against a real kernel: tests/vm/ (label vm).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

// Every operator new call on a thread is counted (alloc_counter.hpp).
#include "support/alloc_counter.hpp"
#include "support/can_pressure.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/tx_guard.hpp"
#include "lqdg/host/socketcan.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::test::PressureChecker;
using lqdg::test::pressure_frames;

constexpr std::uint8_t kNode = 10;

/// A bus whose write results come from a script; records what was written.
struct ScriptedBus {
  std::vector<dc::WriteResult> script;  ///< consumed front to back; `ok` once exhausted
  std::size_t next = 0;
  std::vector<dc::CanFrame> written;
  std::size_t calls = 0;
  dc::WriteResult operator()(const dc::CanFrame& f) {
    ++calls;
    const dc::WriteResult r = next < script.size() ? script[next++] : dc::WriteResult::ok;
    if (r == dc::WriteResult::ok) written.push_back(f);
    return r;
  }
};

TEST(TxGuard, WritesEverythingWhenTheBusTakesIt) {
  dc::TxGuard g(10'000);
  ScriptedBus bus;
  for (std::uint32_t seq = 0; seq < 3; ++seq) {
    for (const auto& f : pressure_frames(seq, kNode)) EXPECT_TRUE(g.offer(f, 0, std::ref(bus)));
  }
  EXPECT_EQ(bus.written.size(), 18U);
  EXPECT_EQ(g.counters().transfers_started, 3U);
  EXPECT_EQ(g.counters().transfers_sent, 3U);
  EXPECT_EQ(g.counters().transfers_aborted, 0U);
  EXPECT_EQ(g.in_flight(), 0U);
}

TEST(TxGuard, RefusedFrameIsOfferedAgainWithinTheBudget) {
  dc::TxGuard g(10'000);
  ScriptedBus bus;
  bus.script = {dc::WriteResult::ok, dc::WriteResult::busy, dc::WriteResult::busy};
  const auto f = pressure_frames(7, kNode);
  EXPECT_TRUE(g.offer(f[0], 1'000, std::ref(bus)));
  EXPECT_FALSE(g.offer(f[1], 1'000, std::ref(bus)));  // refused: keep it
  EXPECT_TRUE(g.refusing());
  EXPECT_FALSE(g.offer(f[1], 10'999, std::ref(bus)));  // 9.999 ms of refusals: still ours
  EXPECT_TRUE(g.offer(f[1], 11'000, std::ref(bus)));   // went through on the third try
  EXPECT_FALSE(g.refusing());
  for (std::size_t i = 2; i < f.size(); ++i) EXPECT_TRUE(g.offer(f[i], 11'000, std::ref(bus)));
  EXPECT_EQ(bus.written.size(), 6U);
  EXPECT_EQ(g.counters().busy_refusals, 2U);
  EXPECT_EQ(g.counters().transfers_sent, 1U);
  PressureChecker c(kNode);
  for (const auto& w : bus.written) c.frame(w.id, w.data.data(), w.len);
  EXPECT_EQ(c.complete(), std::vector<std::uint32_t>({7}));
}

TEST(TxGuard, BudgetRunOutAbortsTheRestOfTheTransferWithoutWritingIt) {
  dc::TxGuard g(10'000);
  ScriptedBus bus;
  bus.script = {dc::WriteResult::ok, dc::WriteResult::ok, dc::WriteResult::busy,
                dc::WriteResult::busy};
  const auto f = pressure_frames(1, kNode);
  EXPECT_TRUE(g.offer(f[0], 0, std::ref(bus)));
  EXPECT_TRUE(g.offer(f[1], 0, std::ref(bus)));
  EXPECT_FALSE(g.offer(f[2], 100, std::ref(bus)));
  EXPECT_TRUE(g.offer(f[2], 10'100, std::ref(bus)));  // budget spent: dropped, transfer aborted
  const std::size_t calls = bus.calls;
  for (std::size_t i = 3; i < f.size(); ++i) EXPECT_TRUE(g.offer(f[i], 10'100, std::ref(bus)));
  EXPECT_EQ(bus.calls, calls) << "frames of an aborted transfer must not be written";
  EXPECT_EQ(g.counters().transfers_aborted, 1U);
  EXPECT_EQ(g.counters().aborts_on_budget, 1U);
  EXPECT_EQ(g.counters().frames_dropped, 4U);
  EXPECT_EQ(g.in_flight(), 0U);
  // The next transfer starts clean once the bus takes frames again.
  for (const auto& fr : pressure_frames(2, kNode)) EXPECT_TRUE(g.offer(fr, 10'200, std::ref(bus)));
  EXPECT_EQ(g.counters().transfers_sent, 1U);
  EXPECT_EQ(g.counters().transfers_started, 2U);
  PressureChecker c(kNode);
  for (const auto& w : bus.written) c.frame(w.id, w.data.data(), w.len);
  EXPECT_EQ(c.complete(), std::vector<std::uint32_t>({2}));
}

TEST(TxGuard, FailedWriteAbortsAtOnceAndAnotherTransferIsUntouched) {
  dc::TxGuard g(10'000);
  ScriptedBus bus;
  const auto a = pressure_frames(3, kNode, 16);
  const auto b = pressure_frames(4, kNode, 2);  // another CAN ID (priority), same TID space
  ASSERT_NE(a[0].id, b[0].id);
  EXPECT_TRUE(g.offer(a[0], 0, std::ref(bus)));
  bus.script.resize(bus.next, dc::WriteResult::ok);
  bus.script.push_back(dc::WriteResult::failed);
  EXPECT_TRUE(g.offer(a[1], 0, std::ref(bus)));  // failed: a is aborted
  EXPECT_EQ(g.counters().aborts_on_failure, 1U);
  // b is queued in the middle of a's remaining frames (higher priority), and goes out whole.
  for (const auto& f : b) EXPECT_TRUE(g.offer(f, 0, std::ref(bus)));
  for (std::size_t i = 2; i < a.size(); ++i) EXPECT_TRUE(g.offer(a[i], 0, std::ref(bus)));
  EXPECT_EQ(bus.written.size(), 1U + b.size());
  EXPECT_EQ(g.counters().transfers_sent, 1U);
  EXPECT_EQ(g.counters().transfers_aborted, 1U);
  EXPECT_EQ(g.in_flight(), 0U);
}

TEST(TxGuard, SingleFrameAbortIsCountedAsStartedAndAborted) {
  dc::TxGuard g(0);  // no budget: the first refusal aborts
  ScriptedBus bus;
  bus.script = {dc::WriteResult::busy};
  dc::CanFrame f{};
  f.id = 0x00040A0AU;
  f.len = 1;
  f.data[0] = dc::tail::make(true, true, false, 5);
  EXPECT_TRUE(g.offer(f, 0, std::ref(bus)));
  EXPECT_EQ(g.counters().transfers_started, 1U);
  EXPECT_EQ(g.counters().transfers_aborted, 1U);
  EXPECT_EQ(g.counters().frames_dropped, 1U);
  EXPECT_TRUE(bus.written.empty());
}

// The host's version of the VM pressure test: a bus that refuses in random bursts, the TxQueue
// flushed the way FlightStack::flush does it, and the same checker on what was written.
TEST(TxGuard, RandomRefusalsNeverReorderAndAccountForEveryTransfer) {
  std::mt19937 rng(12345);
  dc::TxGuard g(6'000);
  dc::TxQueue<64> q;
  std::vector<dc::CanFrame> written;
  std::set<std::uint32_t> aborted_seqs;
  std::uint32_t refuse_left = 0;
  auto write = [&](const dc::CanFrame& f) {
    if (refuse_left > 0) {
      --refuse_left;
      return dc::WriteResult::busy;
    }
    if (rng() % 23 == 0) refuse_left = static_cast<std::uint32_t>(rng() % 12);  // bursts of up to 11 refusals
    written.push_back(f);
    return dc::WriteResult::ok;
  };
  constexpr std::uint32_t kTransfers = 3000;
  std::uint32_t offered = 0, current_seq = 0;
  std::uint64_t now = 0;
  while (offered < kTransfers || !q.empty()) {
    if (offered < kTransfers && q.push(pressure_frames(offered, kNode))) ++offered;
    for (int i = 0; i < 4; ++i) {  // four frames per 1 ms step: a busy bus
      const dc::CanFrame* f = q.front();
      if (f == nullptr) break;
      if ((f->data[f->len - 1U] & dc::tail::kStart) != 0U) {
        current_seq = lqdg::test::pressure_seq(f->data.data());
      }
      const std::uint64_t aborted_before = g.counters().transfers_aborted;
      if (!g.offer(*f, now, write)) break;
      if (g.counters().transfers_aborted != aborted_before) aborted_seqs.insert(current_seq);
      q.pop();
    }
    now += 1'000;
  }
  const auto& c = g.counters();
  EXPECT_EQ(c.transfers_started, kTransfers);
  EXPECT_EQ(c.transfers_sent + c.transfers_aborted, kTransfers);
  EXPECT_GT(c.transfers_aborted, 0U) << "the test should exercise aborts";
  EXPECT_GT(c.transfers_sent, kTransfers / 2);
  PressureChecker chk(kNode);
  for (const auto& w : written) chk.frame(w.id, w.data.data(), w.len);
  EXPECT_EQ(chk.bad_frames(), 0U);
  EXPECT_EQ(chk.orphans(), 0U) << "a frame went out after an earlier one of its transfer was lost";
  EXPECT_EQ(chk.out_of_order(), 0U);
  EXPECT_GT(chk.cut(), 0U) << "some aborts should have cut transfers after their start";
  ASSERT_EQ(chk.complete().size(), c.transfers_sent);
  std::set<std::uint32_t> complete(chk.complete().begin(), chk.complete().end());
  for (std::uint32_t s = 0; s < kTransfers; ++s) {
    EXPECT_NE(complete.count(s) == 1, aborted_seqs.count(s) == 1) << "transfer " << s;
  }
}

TEST(TxQueue, NewerEscCommandReplacesAnUnsentOne) {
  dc::ControllerNode<double>::Settings s{};
  dc::ControllerNode<double> node(s, 0);
  ASSERT_TRUE(node.send_esc_command({1, 2, 3, 4}));
  ASSERT_TRUE(node.send_esc_command({5, 6, 7, 8}));
  ASSERT_TRUE(node.send_esc_command({9, 10, 11, 12}));
  EXPECT_EQ(node.tx().size(), 1U);
  EXPECT_EQ(node.tx().replaced(), 2U);
  dc::RawCommand cmd{};
  dc::Receiver<2, 64, 1> rx(0);
  ASSERT_TRUE(rx.subscribe(dc::RawCommand::kType));
  const dc::CanFrame* f = node.tx().front();
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(rx.accept(0, f->id, f->data.data(), f->len).status, dc::RxStatus::complete);
  ASSERT_EQ(dc::decode_transfer(rx.transfer(), cmd), dc::DecodeStatus::ok);
  ASSERT_EQ(cmd.cmd.len, 4U);
  EXPECT_EQ(cmd.cmd.items[0], 9);
  EXPECT_EQ(cmd.cmd.items[3], 12);
  EXPECT_EQ(f->data[f->len - 1U] & dc::tail::kTransferIdMask, 2) << "the newest TID";
}

TEST(TxQueue, PushLatestNeverTouchesFramesOfAMultiFrameTransfer) {
  dc::TxQueue<16> q;
  const auto m = pressure_frames(0, kNode);
  ASSERT_TRUE(q.push(m));
  dc::CanFrame single = m[0];
  single.len = 1;
  single.data = {};
  single.data[0] = dc::tail::make(true, true, false, 3);
  ASSERT_TRUE(q.push_latest(single));  // same CAN ID, but the queued ones are multi-frame
  EXPECT_EQ(q.size(), 7U);
  EXPECT_EQ(q.replaced(), 0U);
  EXPECT_EQ(*q.front(), m[0]);
}

TEST(ReceiveFilters, PassExactlyTheNodesTraffic) {
  dc::ControllerNode<double>::Settings s{};
  s.node.node_id = kNode;
  s.ahrs.node_id = 20;
  s.esc.node_id = {31, 32, 33, 33};
  const dc::IdFilters f = dc::ControllerNode<double>(s, 0).receive_filters();
  EXPECT_EQ(f.count, 6U);  // AHRS, three distinct ESCs, NodeStatus, GetNodeInfo
  auto msg = [](std::uint16_t type, std::uint8_t src, std::uint8_t prio = 8) {
    dc::TransferMeta m{};
    m.data_type_id = type;
    m.source = src;
    m.priority = prio;
    return dc::make_can_id(m);
  };
  auto svc = [](bool request, std::uint8_t type, std::uint8_t src, std::uint8_t dst) {
    dc::TransferMeta m{};
    m.kind = request ? dc::TransferKind::request : dc::TransferKind::response;
    m.data_type_id = type;
    m.source = src;
    m.destination = dst;
    return dc::make_can_id(m);
  };
  EXPECT_TRUE(f.accepts(msg(dc::AhrsSolution::kType.id, 20)));
  EXPECT_TRUE(f.accepts(msg(dc::AhrsSolution::kType.id, 20, 31)));
  EXPECT_FALSE(f.accepts(msg(dc::AhrsSolution::kType.id, 21)));
  EXPECT_TRUE(f.accepts(msg(dc::EscStatusMessage::kType.id, 32)));
  EXPECT_FALSE(f.accepts(msg(dc::EscStatusMessage::kType.id, 34)));
  EXPECT_TRUE(f.accepts(msg(dc::NodeStatus::kType.id, 99)));
  EXPECT_FALSE(f.accepts(msg(dc::RawCommand::kType.id, 20)));
  EXPECT_FALSE(f.accepts(msg(lqdg::test::kPressureType.id, kNode)));
  EXPECT_TRUE(f.accepts(svc(true, dc::GetNodeInfoRequest::kType.id, 5, kNode)));
  EXPECT_FALSE(f.accepts(svc(true, dc::GetNodeInfoRequest::kType.id, 5, kNode + 1)));
  EXPECT_FALSE(f.accepts(svc(false, dc::GetNodeInfoRequest::kType.id, 5, kNode)));
  EXPECT_FALSE(f.accepts(svc(true, 11, 5, kNode)));  // param.GetSet: not served

  s.esc.node_id = {31, 0, 33, 34};  // a slot for any node: one filter for all ESCs
  s.ahrs.node_id = 0;               // no AHRS configured: from anyone (refused by the parser)
  const dc::IdFilters g = dc::ControllerNode<double>(s, 0).receive_filters();
  EXPECT_EQ(g.count, 4U);
  EXPECT_TRUE(g.accepts(msg(dc::EscStatusMessage::kType.id, 77)));
  EXPECT_TRUE(g.accepts(msg(dc::AhrsSolution::kType.id, 77)));
}

TEST(PressureChecker, FailsOnALostReorderedOrCorruptedFrame) {
  auto run = [](auto mutate) {
    std::vector<dc::CanFrame> stream;
    for (std::uint32_t s = 0; s < 4; ++s) {
      for (const auto& f : pressure_frames(s, kNode)) stream.push_back(f);
    }
    mutate(stream);
    PressureChecker c(kNode);
    for (const auto& f : stream) c.frame(f.id, f.data.data(), f.len);
    return c;
  };
  const PressureChecker ok = run([](std::vector<dc::CanFrame>&) {});
  EXPECT_EQ(ok.complete(), std::vector<std::uint32_t>({0, 1, 2, 3}));
  EXPECT_EQ(ok.bad_frames() + ok.orphans() + ok.cut() + ok.out_of_order(), 0U);

  const PressureChecker lost = run([](std::vector<dc::CanFrame>& s) { s.erase(s.begin() + 8); });
  EXPECT_EQ(lost.complete(), std::vector<std::uint32_t>({0, 2, 3}));
  EXPECT_EQ(lost.bad_frames(), 1U);  // frame 3 of transfer 1 where frame 2 was due
  EXPECT_EQ(lost.orphans(), 2U);     // its frames 4 and 5

  const PressureChecker cut = run([](std::vector<dc::CanFrame>& s) {
    s.erase(s.begin() + 9, s.begin() + 12);  // transfer 1 stops after 3 frames (an abort)
  });
  EXPECT_EQ(cut.complete(), std::vector<std::uint32_t>({0, 2, 3}));
  EXPECT_EQ(cut.cut(), 1U);
  EXPECT_EQ(cut.bad_frames() + cut.orphans(), 0U);

  const PressureChecker repeated =
      run([](std::vector<dc::CanFrame>& s) { s.insert(s.begin() + 8, s[7]); });
  EXPECT_EQ(repeated.complete(), std::vector<std::uint32_t>({0, 2, 3}));

  const PressureChecker swapped =
      run([](std::vector<dc::CanFrame>& s) { std::swap(s[7], s[8]); });
  EXPECT_EQ(swapped.complete(), std::vector<std::uint32_t>({0, 2, 3}));

  const PressureChecker corrupt = run([](std::vector<dc::CanFrame>& s) { s[15].data[2] ^= 1U; });
  EXPECT_EQ(corrupt.complete(), std::vector<std::uint32_t>({0, 1, 3}));

  const PressureChecker reordered = run([](std::vector<dc::CanFrame>& s) {
    std::rotate(s.begin(), s.begin() + 6, s.begin() + 12);  // transfer 1 before 0
  });
  EXPECT_EQ(reordered.out_of_order(), 1U);
}

TEST(SocketCanOpen, ErrorsSayWhatToDo) {
  using lqdg::host::describe_open_error;
  EXPECT_NE(describe_open_error("socket", EAFNOSUPPORT, "can0").find("modprobe can-raw"),
            std::string::npos);
  EXPECT_NE(describe_open_error("interface lookup", ENODEV, "can7").find("no network interface 'can7'"),
            std::string::npos);
  EXPECT_NE(describe_open_error("socket", EACCES, "can0").find("permission denied"),
            std::string::npos);
  EXPECT_NE(describe_open_error("interface flags", ENETDOWN, "can0").find("ip link set can0 up"),
            std::string::npos);
  EXPECT_NE(describe_open_error("interface type", ENOTSUP, "eth0").find("not a CAN interface"),
            std::string::npos);
}

// On a build machine without CAN the driver says so; on a desktop with CAN it says the
// interface does not exist. Either way it refuses, with the reason, and stays closed.
TEST(SocketCanOpen, RefusesWithTheReasonOnThisHost) {
  lqdg::host::SocketCanOptions o;
  o.interface = "lqdgnosuch0";
  lqdg::host::SocketCan bus(o, dc::IdFilters{});
  EXPECT_FALSE(bus.open());
  EXPECT_FALSE(bus.is_open());
  const std::string& e = bus.error();
  EXPECT_TRUE(e.find("no SocketCAN") != std::string::npos ||
              e.find("no network interface 'lqdgnosuch0'") != std::string::npos)
      << e;
  o.interface = "a-name-longer-than-ifnamsiz";
  lqdg::host::SocketCan bad(o, dc::IdFilters{});
  EXPECT_FALSE(bad.open());
  EXPECT_NE(bad.error().find("longer than 15"), std::string::npos) << bad.error();
  // Closed: nothing received, every frame refused... as an aborted transfer, never a hang.
  dc::CanFrame f{};
  std::uint64_t t = 0;
  EXPECT_FALSE(bus.receive(f, t));
  f.len = 1;
  f.data[0] = dc::tail::make(true, true, false, 0);
  EXPECT_TRUE(bus.send(f));
  EXPECT_EQ(bus.tx_counters().transfers_aborted, 1U);
}

// While the bus is unusable the loop keeps calling receive() (which tries to re-open it once
// per interval) and send(): none of that may allocate, however often it fails.
TEST(SocketCanOpen, RetryingAnUnusableBusAllocatesNothing) {
  lqdg::host::SocketCanOptions o;
  o.interface = "lqdgnosuch0";
  o.reopen_interval_us = 0;  // try on every receive()
  lqdg::host::SocketCan bus(o, dc::IdFilters{});
  ASSERT_FALSE(bus.open());
  dc::CanFrame f{};
  f.len = 1;
  f.data[0] = dc::tail::make(true, true, false, 0);
  std::uint64_t t = 0;
  const long before = lqdg_test::thread_allocations();
  for (int i = 0; i < 1000; ++i) {
    EXPECT_FALSE(bus.receive(f, t));
    EXPECT_TRUE(bus.send(f));
  }
  EXPECT_EQ(lqdg_test::thread_allocations() - before, 0);
  EXPECT_EQ(bus.counters().reopen_attempts, 1000U);
  EXPECT_EQ(bus.counters().reopens, 0U);
  EXPECT_FALSE(bus.error().empty());  // worded only now, outside the loop
}

}  // namespace
