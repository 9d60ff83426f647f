// The SocketCAN driver's logic that needs no kernel CAN (src/socketcan.cpp on this CAN-less
// host): open errors worded with what to do, refusing with the reason and staying closed, and
// retrying an unusable bus without allocating. The same driver against a real kernel:
// tests/vm/test_socketcan_vm.cpp (label vm).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <string>

// Every operator new call on a thread is counted (alloc_counter.hpp).
#include "support/alloc_counter.hpp"
#include "lqdg/dronecan/can_id.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/tx_guard.hpp"
#include "lqdg/host/socketcan.hpp"

namespace {

namespace dc = lqdg::dronecan;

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
