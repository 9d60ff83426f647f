// The TX queue (include/lqdg/dronecan/tx_queue.hpp): arbitration order, a transfer queued
// whole or not at all, and push_latest, with which the node replaces an unsent ESC command.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/tx_queue.hpp"
#include "support/can_pressure.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::test::pressure_frames;

constexpr std::uint8_t kNode = 10;

TEST(DroneCanTransport, TxQueueIsPriorityOrderedFifoAndAllOrNothing) {
  dc::TxQueue<6> q;
  auto f = [](std::uint32_t id, std::uint8_t tag) {
    dc::CanFrame x{};
    x.id = id;
    x.len = 1;
    x.data[0] = tag;
    return x;
  };
  const std::array<dc::CanFrame, 3> low{f(0x1F000100, 1), f(0x1F000100, 2), f(0x1F000100, 3)};
  const std::array<dc::CanFrame, 1> high{f(0x00000100, 9)};
  const std::array<dc::CanFrame, 2> low2{f(0x1F000100, 4), f(0x1F000100, 5)};
  EXPECT_TRUE(q.push(low));
  EXPECT_TRUE(q.push(high));
  EXPECT_TRUE(q.push(low2));
  const std::array<dc::CanFrame, 1> more{f(0x10000000, 7)};
  EXPECT_FALSE(q.push(low));  // 3 more do not fit in 6: nothing queued
  EXPECT_EQ(q.size(), 6U);
  EXPECT_EQ(q.refused_transfers(), 1U);
  std::vector<int> order;
  while (const dc::CanFrame* x = q.front()) {
    order.push_back(x->data[0]);
    q.pop();
  }
  EXPECT_EQ(order, (std::vector<int>{9, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(q.push(more));
  q.pop();
  q.pop();  // popping an empty queue is harmless
  EXPECT_TRUE(q.empty());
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

}  // namespace
