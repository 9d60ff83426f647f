// The transmit guard (include/lqdg/dronecan/tx_guard.hpp): the retry budget, aborted
// transfers and their accounting, with a scripted bus and with random refusals, checked by the
// pressure test's checker (support/can_pressure.hpp). The same guard in the SocketCAN driver
// against a real kernel: tests/vm/ (label vm).
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include "lqdg/dronecan/tx_guard.hpp"
#include "lqdg/dronecan/tx_queue.hpp"
#include "support/can_pressure.hpp"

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

}  // namespace
