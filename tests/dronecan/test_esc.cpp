// The ESC side (include/lqdg/dronecan/esc.hpp): the RawCommand the loop's commands become, and
// the tracker of esc.Status (slots, node binding, error counts, restarts, conflicts, the
// node's own health); the tracker in float and in double.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <optional>

#include "lqdg/dronecan/esc.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "support/dronecan_frames.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)

// The tracker runs in float and in double.
template <typename S>
class DroneCanScalar : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(DroneCanScalar, Scalars);

TYPED_TEST(DroneCanScalar, EscTrackerSlotsAndErrors) {  // typed on S as well
  using S = TypeParam;
  dc::EscSettings cfg{};
  cfg.node_id = {20, 21, 0, 0};
  dc::EscTracker<S> t(cfg);
  auto st = [](std::uint8_t index, std::uint32_t errors, std::int32_t rpm) {
    return dc::EscStatusMessage{errors, 24.0F, 1.0F, 300.0F, rpm, 10, index};
  };
  EXPECT_EQ(t.accept(st(0, 3, 1000), 20, 100), dc::EscReject::none);
  EXPECT_EQ(t.accept(st(1, 0, 1100), 20, 100), dc::EscReject::wrong_node);
  EXPECT_EQ(t.accept(st(4, 0, 1100), 20, 100), dc::EscReject::index_out_of_range);
  EXPECT_EQ(t.accept(st(2, 7, 1200), 22, 100), dc::EscReject::none);
  auto s = t.status(200);
  EXPECT_TRUE(s[0].seen);
  EXPECT_FALSE(s[1].seen);
  EXPECT_TRUE(s[2].seen);
  EXPECT_FALSE(s[0].error);  // a non-zero count on first sight is history, not a new error
  EXPECT_EQ(s[0].rpm, S(1000));
  EXPECT_EQ(s[0].last_us, 100U);
  // error_count rises: error for error_hold_us
  EXPECT_EQ(t.accept(st(0, 4, 1000), 20, 200'000), dc::EscReject::none);
  EXPECT_TRUE(t.status(300'000)[0].error);
  EXPECT_TRUE(t.status(1'200'000)[0].error);
  EXPECT_FALSE(t.status(1'200'001)[0].error);
  EXPECT_EQ(t.counters().error_count_increases, 1U);
  // a decrease is a restart
  EXPECT_EQ(t.accept(st(0, 0, 0), 20, 1'300'000), dc::EscReject::none);
  EXPECT_FALSE(t.status(1'300'000)[0].error);
  EXPECT_EQ(t.counters().restarts, 1U);
  // two nodes on one index
  EXPECT_EQ(t.accept(st(2, 7, 1200), 23, 1'400'000), dc::EscReject::none);
  EXPECT_EQ(t.counters().conflicts, 0U);  // node 22 was last heard 1.3 s ago: a replacement
  EXPECT_EQ(t.accept(st(2, 7, 1200), 22, 1'500'000), dc::EscReject::none);
  EXPECT_EQ(t.counters().conflicts, 1U);
  EXPECT_TRUE(t.status(1'500'000)[2].error);
  // the node's own health
  dc::NodeStatus ns{};
  ns.health = dc::NodeStatus::kHealthError;
  t.on_node_status(20, ns, 2'000'000);
  EXPECT_TRUE(t.status(2'000'000)[0].error);
  EXPECT_TRUE(t.status(5'000'000)[0].error);
  EXPECT_FALSE(t.status(5'000'001)[0].error);  // that NodeStatus is older than 3 s
  ns.health = dc::NodeStatus::kHealthWarning;
  t.on_node_status(20, ns, 5'100'000);
  EXPECT_FALSE(t.status(5'100'000)[0].error);
  // through a transfer
  dc::Receiver<4, 96, 4> rx;
  ASSERT_TRUE(rx.subscribe(dc::EscStatusMessage::kType));
  const auto d = feed(rx, NotesFrames::status());
  ASSERT_EQ(d.size(), 1U);
  dc::EscTracker<S> t2{};
  EXPECT_EQ(t2.accept(as_transfer(d[0])), dc::EscReject::none);
  EXPECT_EQ(t2.status(0)[2].rpm, S(-12000));
  Delivered bad = d[0];
  bad.payload.pop_back();
  EXPECT_EQ(t2.accept(as_transfer(bad)), dc::EscReject::decode_error);
}

TEST(DroneCanEsc, RawCommandFromLoopCommands) {
  const dc::RawCommand m = dc::make_raw_command({0, 8191, 9000, 65535});
  ASSERT_EQ(m.cmd.len, 4U);
  EXPECT_EQ(m.cmd.items[0], 0);
  EXPECT_EQ(m.cmd.items[1], 8191);
  EXPECT_EQ(m.cmd.items[2], 8191);
  EXPECT_EQ(m.cmd.items[3], 8191);
  std::array<std::uint8_t, 35> buf{};
  EXPECT_EQ(dc::serialize(m, buf), std::optional<std::size_t>(7));  // one frame
}

}  // namespace
