// The SocketCAN driver against a real Linux kernel: run inside the qemu VM of tests/vm/vm-run.sh
// (tests/vm/guest_socketcan.sh), as root, with vcan0 up and can-utils on PATH. can-utils are
// the real peers: what we send must appear in candump's log, what cansend and cangen put on the
// bus must (or must not) reach our receive path.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/can_pressure.hpp"
#include "lqdg/host/candump_decode.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/host/socketcan.hpp"

namespace {

namespace dc = lqdg::dronecan;
using lqdg::host::CanEvent;
using lqdg::host::CanEventKind;
using lqdg::host::SocketCan;

constexpr std::uint8_t kNode = 10;
constexpr std::uint8_t kAhrs = 20;
const char* const kIf = "vcan0";

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

int sh(const std::string& cmd) {
  const int r = std::system(cmd.c_str());
  return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
}

std::string hex(const std::uint8_t* d, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02X", d[i]);
    s += b;
  }
  return s;
}

/// `cansend` argument for an extended frame.
std::string cansend_arg(std::uint32_t id, const std::vector<std::uint8_t>& data) {
  char b[16];
  std::snprintf(b, sizeof b, "%08X#", id);
  return std::string(b) + hex(data.data(), data.size());
}

dc::ControllerNode<double>::Settings node_settings() {
  dc::ControllerNode<double>::Settings s{};
  s.node.node_id = kNode;
  s.ahrs.node_id = kAhrs;
  return s;
}

dc::IdFilters filters() { return dc::ControllerNode<double>(node_settings(), 0).receive_filters(); }

std::uint32_t msg_id(std::uint16_t type, std::uint8_t src, std::uint8_t prio = 16) {
  dc::TransferMeta m{};
  m.data_type_id = type;
  m.source = src;
  m.priority = prio;
  return dc::make_can_id(m);
}

/// A background process (candump, cangen) with its stdout in a file.
class Child {
 public:
  Child(std::vector<std::string> argv, const std::string& out) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) dup2(fd, 1);
      std::vector<char*> a;
      for (auto& s : argv) a.push_back(s.data());
      a.push_back(nullptr);
      execvp(a[0], a.data());
      _exit(127);
    }
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  /// SIGINT (candump then flushes its log and exits) and wait.
  int stop() {
    if (pid_ <= 0) return status_;
    kill(pid_, SIGINT);
    int st = 0;
    waitpid(pid_, &st, 0);
    pid_ = -1;
    status_ = st;
    return st;
  }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
};

std::vector<lqdg::host::candump::LogFrame> read_log(const std::string& path) {
  std::vector<lqdg::host::candump::LogFrame> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    lqdg::host::candump::LogFrame f;
    if (const auto k = lqdg::host::candump::parse_line(line, f); k.ok() && *k == lqdg::host::candump::LineKind::frame) {
      out.push_back(f);
    }
  }
  return out;
}

bool log_has(const std::string& path, std::uint32_t id) {
  for (const auto& f : read_log(path)) {
    if (f.extended && f.id == id) return true;
  }
  return false;
}

/// candump on vcan0 into `path`, started and proven to be listening (a marker frame it logged).
std::unique_ptr<Child> start_candump(const std::string& path) {
  auto c = std::make_unique<Child>(
      std::vector<std::string>{"candump", "-L", "-r", "4194304", kIf}, path);
  const std::uint32_t marker = 0x1FFFFF00U;
  for (int i = 0; i < 100; ++i) {
    sh("cansend vcan0 " + cansend_arg(marker, {0xAA}));
    sleep_ms(50);
    if (log_has(path, marker)) return c;
  }
  ADD_FAILURE() << "candump never logged the marker frame";
  return c;
}

/// Receives until `pred(frame)` or `ms` elapse; returns the frames taken.
template <typename Pred>
std::vector<std::pair<dc::CanFrame, std::uint64_t>> receive_until(SocketCan& bus, Pred pred,
                                                                  int ms) {
  std::vector<std::pair<dc::CanFrame, std::uint64_t>> got;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < end) {
    dc::CanFrame f{};
    std::uint64_t t = 0;
    bool hit = false;
    while (bus.receive(f, t)) {
      got.emplace_back(f, t);
      hit = hit || pred(f);
    }
    if (hit) break;
    sleep_ms(2);
  }
  return got;
}

std::unique_ptr<SocketCan> open_bus(std::uint64_t reopen_us = 200'000) {
  lqdg::host::SocketCanOptions o;
  o.interface = kIf;
  o.reopen_interval_us = reopen_us;
  auto bus = std::make_unique<SocketCan>(o, filters());
  EXPECT_TRUE(bus->open()) << bus->error();
  return bus;
}

TEST(RoundTrip, FramesWeSendAppearInCandumpInOrder) {
  auto dump = start_candump("/tmp/rt.log");
  auto bus = open_bus();
  std::vector<dc::CanFrame> sent;
  for (std::uint32_t seq = 0; seq < 3; ++seq) {
    for (const auto& f : lqdg::test::pressure_frames(seq, kNode)) {
      ASSERT_TRUE(bus->send(f));
      sent.push_back(f);
    }
  }
  sleep_ms(300);
  dump->stop();
  std::vector<lqdg::host::candump::LogFrame> ours;
  for (const auto& f : read_log("/tmp/rt.log")) {
    if (f.extended && f.id == sent[0].id) ours.push_back(f);
  }
  ASSERT_EQ(ours.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(ours[i].len, sent[i].len);
    EXPECT_EQ(hex(ours[i].data.data(), ours[i].len), hex(sent[i].data.data(), sent[i].len));
  }
  EXPECT_EQ(bus->tx_counters().transfers_sent, 3U);
}

TEST(RoundTrip, CansendFramesReachUsWithKernelTimestamps) {
  auto bus = open_bus();
  const std::uint32_t id = msg_id(dc::NodeStatus::kType.id, 42);
  const std::uint64_t t0 = lqdg::host::monotonic_us();
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(id, {1, 2, 3, 4, 5, 6, 7, 0xC0})), 0);
  const std::uint64_t t1 = lqdg::host::monotonic_us();
  sleep_ms(100);  // read it late: the timestamp must still say when it arrived
  const std::uint64_t t_read = lqdg::host::monotonic_us();
  const auto got = receive_until(*bus, [&](const dc::CanFrame& f) { return f.id == id; }, 3000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].first.len, 8);
  EXPECT_EQ(got[0].first.data[7], 0xC0);
  EXPECT_GE(got[0].second + 2'000, t0);  // realtime/monotonic offset: within 2 ms
  EXPECT_LE(got[0].second, t1 + 2'000);
  EXPECT_LT(got[0].second + 50'000, t_read) << "stamped on read, not by the kernel";
  EXPECT_EQ(bus->counters().rx_no_timestamp, 0U);
  std::printf("cansend -> receive: stamped %llu us after the call began, read %llu us later\n",
              static_cast<unsigned long long>(got[0].second - std::min(got[0].second, t0)),
              static_cast<unsigned long long>(t_read - got[0].second));
}

TEST(Filters, FramesTheNodeDidNotAskForNeverReachUserSpace) {
  auto bus = open_bus();
  const std::vector<std::string> unwanted = {
      "123#11223344",                                                     // standard ID
      cansend_arg(msg_id(dc::RawCommand::kType.id, kAhrs), {1, 2, 0xC0}),  // a type we send
      cansend_arg(msg_id(dc::AhrsSolution::kType.id, kAhrs + 1), {1, 0xC0}),  // wrong AHRS
      cansend_arg(msg_id(lqdg::test::kPressureType.id, 33), {1, 0xC0}),
      cansend_arg((1U << 16) | 0x8000U | ((kNode + 1U) << 8) | 0x80U | 5U, {0xC0}),  // not to us
      "12345678#R",                                                        // remote frame
  };
  for (const auto& u : unwanted) ASSERT_EQ(sh("cansend vcan0 " + u), 0) << u;
  const std::uint32_t wanted = msg_id(dc::NodeStatus::kType.id, 50);
  const std::uint32_t ahrs = msg_id(dc::AhrsSolution::kType.id, kAhrs);
  const std::uint32_t info = (1U << 16) | 0x8000U | (std::uint32_t{kNode} << 8) | 0x80U | 5U;
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(ahrs, {9, 0xC1})), 0);
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(info, {0xC2})), 0);
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(wanted, {0, 0, 0, 0, 0, 0, 0, 0xC3})), 0);
  const auto got =
      receive_until(*bus, [&](const dc::CanFrame& f) { return f.id == wanted; }, 3000);
  ASSERT_EQ(got.size(), 3U) << "only the AHRS, the GetNodeInfo request and the NodeStatus";
  EXPECT_EQ(got[0].first.id, ahrs);
  EXPECT_EQ(got[1].first.id, info);
  EXPECT_EQ(got[2].first.id, wanted);
  EXPECT_EQ(bus->counters().rx_unfiltered, 0U);
  EXPECT_EQ(bus->counters().rx_refused, 0U) << "the kernel should have dropped them";
}

TEST(ErrorFrames, BecomeHealthEventsAndBusState) {
  auto bus = open_bus();
  // Error frames as a CAN controller's driver would report them (linux/can/error.h):
  // controller RX passive, bus-off, restarted, lost arbitration at bit 5, protocol error, no ACK.
  const std::vector<std::string> frames = {
      "20000004#0010000000000000", "20000040#0000000000000000", "20000100#0000000000000000",
      "20000002#0500000000000000", "20000008#0002080000000000", "20000020#0000000000000000"};
  for (const auto& f : frames) ASSERT_EQ(sh("cansend vcan0 " + f), 0) << f;
  const std::uint32_t marker = msg_id(dc::NodeStatus::kType.id, 51);
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(marker, {0, 0xC0})), 0);
  (void)receive_until(*bus, [&](const dc::CanFrame& f) { return f.id == marker; }, 3000);
  std::vector<CanEventKind> kinds;
  CanEvent e;
  while (bus->pop_event(e)) kinds.push_back(e.kind);
  const std::vector<CanEventKind> want = {
      CanEventKind::error_passive,   CanEventKind::bus_off,
      CanEventKind::restarted,       CanEventKind::error_active,
      CanEventKind::lost_arbitration, CanEventKind::protocol_violation,
      CanEventKind::no_ack};
  ASSERT_EQ(kinds.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(kinds[i], want[i]) << i << ": " << lqdg::host::to_string(kinds[i]);
  }
  const auto& c = bus->counters();
  EXPECT_EQ(c.error_frames, 6U);
  EXPECT_EQ(c.error_passive, 1U);
  EXPECT_EQ(c.bus_off, 1U);
  EXPECT_EQ(c.restarts, 1U);
  EXPECT_EQ(c.lost_arbitration, 1U);
  EXPECT_EQ(c.protocol_violations, 1U);
  EXPECT_EQ(c.no_ack, 1U);
  EXPECT_EQ(bus->state(), lqdg::host::BusState::active);
}

/// Sends a frame now and then and receives, until `kind` is reported or `ms` elapse.
bool wait_event(SocketCan& bus, CanEventKind kind, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  dc::CanFrame ping{};
  ping.id = msg_id(dc::NodeStatus::kType.id, kNode, 31);
  ping.len = 1;
  std::uint8_t tid = 0;
  while (std::chrono::steady_clock::now() < end) {
    ping.data[0] = dc::tail::make(true, true, false, tid++);
    (void)bus.send(ping);
    dc::CanFrame f{};
    std::uint64_t t = 0;
    while (bus.receive(f, t)) {
    }
    CanEvent e;
    while (bus.pop_event(e)) {
      std::printf("  event %s (detail %u)\n", lqdg::host::to_string(e.kind), e.detail);
      if (e.kind == kind) return true;
    }
    sleep_ms(10);
  }
  return false;
}

/// Waits past the reopen interval and lets receive() try again; returns why it failed.
std::string error_after_retry(SocketCan& bus) {
  sleep_ms(static_cast<int>(bus.options().reopen_interval_us / 1000) + 20);
  dc::CanFrame f{};
  std::uint64_t t = 0;
  while (bus.receive(f, t)) {
  }
  std::printf("  while down: %s\n", bus.error().c_str());
  return bus.error();
}

TEST(Interface, DownAndUpAndRecreatedIsSurvived) {
  auto bus = open_bus(50'000);
  ASSERT_EQ(sh("ip link set vcan0 down"), 0);
  EXPECT_TRUE(wait_event(*bus, CanEventKind::interface_down, 3000));
  EXPECT_EQ(bus->state(), lqdg::host::BusState::down);
  EXPECT_NE(error_after_retry(*bus).find("interface 'vcan0' is down"), std::string::npos)
      << bus->error();
  ASSERT_EQ(sh("ip link set vcan0 up"), 0);
  EXPECT_TRUE(wait_event(*bus, CanEventKind::reopened, 3000));

  ASSERT_EQ(sh("ip link del vcan0"), 0);
  EXPECT_TRUE(wait_event(*bus, CanEventKind::interface_down, 3000));
  EXPECT_NE(error_after_retry(*bus).find("no network interface 'vcan0'"), std::string::npos)
      << bus->error();
  ASSERT_EQ(sh("ip link add dev vcan0 type vcan"), 0);
  EXPECT_NE(error_after_retry(*bus).find("interface 'vcan0' is down"), std::string::npos)
      << bus->error();
  ASSERT_EQ(sh("ip link set vcan0 up"), 0);
  EXPECT_TRUE(wait_event(*bus, CanEventKind::reopened, 3000));

  // Frames flow again both ways.
  const std::uint32_t id = msg_id(dc::NodeStatus::kType.id, 43);
  ASSERT_EQ(sh("cansend vcan0 " + cansend_arg(id, {7, 0xC0})), 0);
  const auto got = receive_until(*bus, [&](const dc::CanFrame& f) { return f.id == id; }, 3000);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().first.id, id);
  const auto& c = bus->counters();
  EXPECT_EQ(c.outages, 2U);
  EXPECT_EQ(c.reopens, 2U);
  std::printf("outages %llu, reopen attempts %llu, reopens %llu, transfers aborted while down %llu\n",
              static_cast<unsigned long long>(c.outages),
              static_cast<unsigned long long>(c.reopen_attempts),
              static_cast<unsigned long long>(c.reopens),
              static_cast<unsigned long long>(bus->tx_counters().transfers_aborted));
}

TEST(Open, SaysWhyItCannot) {
  struct Case {
    const char* iface;
    const char* says;
  };
  ASSERT_EQ(sh("ip link add dev vcan9 type vcan"), 0);  // exists, never brought up
  for (const Case& c : {Case{"nosuch0", "no network interface 'nosuch0'"},
                        Case{"lo", "'lo' is not a CAN interface"},
                        Case{"vcan9", "interface 'vcan9' is down"}}) {
    lqdg::host::SocketCanOptions o;
    o.interface = c.iface;
    SocketCan bus(o, filters());
    EXPECT_FALSE(bus.open()) << c.iface;
    EXPECT_NE(bus.error().find(c.says), std::string::npos) << bus.error();
    std::printf("  %s: %s\n", c.iface, bus.error().c_str());
  }
  (void)sh("ip link del vcan9");
}

// Thousands of 6-frame transfers and a RawCommand every step, while cangen floods the bus and
// the interface queue holds 10 frames (a tbf qdisc drains it at about a 1 Mbit/s bus's frame
// rate, so ENOBUFS happens as on a real adapter). Run with the driver's default retry budget
// and with none (abort on the first refusal), which cuts transfers in the middle.
void pressure(std::uint64_t budget_us, int kTransfers) {
  ASSERT_EQ(sh("ip link set vcan0 txqueuelen 10"), 0);
  ASSERT_EQ(sh("tc qdisc replace dev vcan0 root tbf rate 1mbit burst 32 limit 160"), 0);
  auto dump = start_candump("/tmp/pressure.log");
  Child flood({"cangen", kIf, "-g", "0", "-i", "-I", "100", "-L", "8", "-D", "i"},
              "/dev/null");
  lqdg::host::SocketCanOptions o;
  o.interface = kIf;
  o.tx_retry_budget_us = budget_us;
  auto bus = std::make_unique<SocketCan>(o, filters());
  ASSERT_TRUE(bus->open()) << bus->error();

  dc::ControllerNode<double> node(node_settings(), 0);
  auto& q = node.tx();
  std::set<std::uint32_t> aborted;
  std::uint32_t offered = 0, seq_at_head = 0;
  std::uint32_t esc_value = 0;
  std::uint64_t esc_pushed = 0, steps = 0;
  const auto t_start = std::chrono::steady_clock::now();
  auto next = t_start;
  while (offered < static_cast<std::uint32_t>(kTransfers) || !q.empty()) {
    if (offered < static_cast<std::uint32_t>(kTransfers) &&
        q.push(lqdg::test::pressure_frames(offered, kNode))) {
      ++offered;
    }
    if (offered < static_cast<std::uint32_t>(kTransfers)) {
      // A step number in two 13-bit commands (RawCommand values are 14-bit signed).
      ++esc_value;
      const auto lo = static_cast<std::uint16_t>(esc_value & 0x1FFFU);
      const auto hi = static_cast<std::uint16_t>(esc_value >> 13);
      if (node.send_esc_command({lo, hi, 0, 0})) ++esc_pushed;
    }
    for (int i = 0; i < 16; ++i) {  // the loop's TX flush, as FlightStack::flush
      const dc::CanFrame* f = q.front();
      if (f == nullptr) break;
      const bool test_frame = dc::parse_can_id(f->id).data_type_id == lqdg::test::kPressureType.id;
      if (test_frame && (f->data[f->len - 1U] & dc::tail::kStart) != 0U) {
        seq_at_head = lqdg::test::pressure_seq(f->data.data());
      }
      const std::uint64_t before = bus->tx_counters().transfers_aborted;
      if (!bus->send(*f)) break;
      if (test_frame && bus->tx_counters().transfers_aborted != before) aborted.insert(seq_at_head);
      q.pop();
    }
    ++steps;
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
    if (std::chrono::steady_clock::now() - t_start > std::chrono::seconds(240)) {
      FAIL() << "pressure loop did not finish in 240 s";
    }
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  flood.stop();
  sleep_ms(500);
  dump->stop();

  // What candump saw.
  lqdg::test::PressureChecker chk(kNode);
  std::vector<std::int64_t> esc_seen;
  std::uint64_t flood_frames = 0, esc_frames = 0;
  const std::uint32_t esc_id = msg_id(dc::RawCommand::kType.id, kNode, 0);
  dc::Receiver<2, 64, 1> esc_rx(dc::Receiver<2, 64, 1>::Monitor{});
  (void)esc_rx.subscribe(dc::RawCommand::kType, kNode);
  for (const auto& f : read_log("/tmp/pressure.log")) {
    if (!f.extended) {
      ++flood_frames;
      continue;
    }
    chk.frame(f.id, f.data.data(), f.len);
    if (f.id == esc_id) ++esc_frames;
    if (f.id == esc_id &&
        esc_rx.accept(0, f.id, f.data.data(), f.len).status == dc::RxStatus::complete) {
      dc::RawCommand cmd{};
      if (dc::decode_transfer(esc_rx.transfer(), cmd) == dc::DecodeStatus::ok && cmd.cmd.len >= 2) {
        esc_seen.push_back(cmd.cmd.items[0] + (cmd.cmd.items[1] << 13));
      }
    }
  }
  const auto& tx = bus->tx_counters();
  std::printf(
      "pressure, retry budget %llu us: %d transfers offered in %.1f s (%llu steps); sent %llu, aborted %llu (budget "
      "%llu, failure %llu); busy refusals %llu; frames written %llu, dropped %llu\n"
      "  candump: %zu complete test transfers, %llu test frames, %llu flood frames; %llu cut "
      "short, %llu bad frames, %llu orphans\n"
      "  ESC commands: %llu queued, %llu replaced while unsent, %zu on the bus\n",
      static_cast<unsigned long long>(budget_us), kTransfers, secs,
      static_cast<unsigned long long>(steps),
      static_cast<unsigned long long>(tx.transfers_sent),
      static_cast<unsigned long long>(tx.transfers_aborted),
      static_cast<unsigned long long>(tx.aborts_on_budget),
      static_cast<unsigned long long>(tx.aborts_on_failure),
      static_cast<unsigned long long>(tx.busy_refusals),
      static_cast<unsigned long long>(tx.frames_written),
      static_cast<unsigned long long>(tx.frames_dropped), chk.complete().size(),
      static_cast<unsigned long long>(chk.frames()), static_cast<unsigned long long>(flood_frames),
      static_cast<unsigned long long>(chk.cut()), static_cast<unsigned long long>(chk.bad_frames()),
      static_cast<unsigned long long>(chk.orphans()),
      static_cast<unsigned long long>(esc_pushed), static_cast<unsigned long long>(q.replaced()),
      esc_seen.size());

  EXPECT_GT(tx.busy_refusals, 0U) << "the bus never pushed back: no pressure";
  EXPECT_GT(flood_frames, 1000U) << "cangen did not flood";
  // Every frame the driver wrote is on the bus, and nothing else of ours is.
  EXPECT_EQ(chk.frames() + esc_frames, tx.frames_written);
  // Accounting: every transfer the driver started ended as sent or aborted.
  EXPECT_EQ(tx.transfers_sent + tx.transfers_aborted, tx.transfers_started);
  EXPECT_EQ(bus->tx_guard().in_flight(), 0U);
  // The test transfers: complete and in order on the bus exactly when not aborted.
  EXPECT_EQ(chk.bad_frames(), 0U) << "a frame lost, swapped or repeated inside a transfer";
  EXPECT_EQ(chk.orphans(), 0U) << "frames of a transfer went out after one of it was dropped";
  EXPECT_EQ(chk.out_of_order(), 0U);
  const std::set<std::uint32_t> complete(chk.complete().begin(), chk.complete().end());
  EXPECT_EQ(complete.size(), chk.complete().size()) << "a transfer appeared twice";
  std::uint32_t mismatches = 0;
  for (std::uint32_t s = 0; s < offered; ++s) {
    if ((complete.count(s) == 1) == (aborted.count(s) == 1)) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0U) << "transfers neither complete on the bus nor counted aborted";
  EXPECT_EQ(complete.size() + aborted.size(), static_cast<std::size_t>(kTransfers));
  // ESC commands never go out stale: the values on the bus only increase.
  for (std::size_t i = 1; i < esc_seen.size(); ++i) {
    ASSERT_GT(esc_seen[i], esc_seen[i - 1]) << "an older ESC command after a newer one";
  }
  if (budget_us > 0) {  // with no budget a refused command is dropped, never left to replace
    EXPECT_GT(q.replaced(), 0U) << "no ESC command was ever superseded: no pressure on them";
  }
  if (budget_us == 0) {
    // No retry at all: every refusal aborts, so test transfers are cut after some of their
    // frames went out. Receivers see those as incomplete, never as a delivered transfer.
    EXPECT_GT(aborted.size(), 0U) << "a zero budget should abort test transfers";
    EXPECT_GT(chk.cut(), 0U) << "no transfer was cut after its first frames";
  }
  std::printf("  test transfers aborted: %zu, complete on the bus: %zu\n", aborted.size(),
              complete.size());
  (void)sh("tc qdisc del dev vcan0 root");
}

int transfers() {
  const char* n = std::getenv("LQDG_VM_TRANSFERS");
  return n != nullptr ? std::atoi(n) : 2000;
}

TEST(Pressure, DefaultBudgetEveryTransferCompleteAndInOrderOrCountedAborted) {
  pressure(lqdg::host::SocketCanOptions{}.tx_retry_budget_us, transfers());
}

TEST(Pressure, ZeroBudgetAbortsTransfersAndCountsEveryOne) { pressure(0, transfers()); }

}  // namespace
