// The firmware's command reader (src/command_lcm.cpp) and the operator's link
// (src/operator_link.cpp) against each other over real UDP multicast, run inside a private
// network namespace (tests/support/in_netns.sh; ctest "test_command_lcm"). The loop is the
// real control loop on the linear rig (support/linear_rig.hpp), stepped every 2 ms by a thread
// as the firmware's runner does (poll, step, report), or step by step where the order of
// arrival matters.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lqdg_lcm/event_t.hpp"

#include "lqdg/base/units.hpp"
#include "lqdg/config/defaults.hpp"
#include "lqdg/control/loop_instances.hpp"
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/operator_link.hpp"
#include "lqdg/host/text_format.hpp"
#include "support/linear_rig.hpp"

namespace lqdg::host {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/lqdg-cmd-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

const LoopSetup<double>& setup() {
  static const LoopSetup<double> s = make_loop_setup<double>(default_rig_config());
  return s;
}

/// The firmware's side: the reader and the loop on the linear rig, stepped as the runner does.
class Firmware {
 public:
  explicit Firmware(CommandReaderOptions o, bool run = true) : rig_(setup()) {
    rig_.in.command.heartbeat = false;  // only what arrives feeds the watchdog
    auto c = LcmCommands::open(std::move(o));
    EXPECT_TRUE(c) << c.message();
    if (c) cmds_ = std::move(*c);
    if (run) start();
  }
  ~Firmware() {
    pause();
    if (cmds_) cmds_->stop();
  }
  void start() {
    running_ = true;
    thread_ = std::thread([this] {
      while (running_) {
        step();
        std::this_thread::sleep_for(2ms);
      }
    });
  }
  void pause() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  void step() {
    std::lock_guard<std::mutex> lock(m_);
    (void)cmds_->poll(rig_.in.command);
    rig_.step();
    cmds_->report(rig_.out.telemetry.event, rig_.loop.state());
  }
  LoopState state() {
    std::lock_guard<std::mutex> lock(m_);
    return rig_.loop.state();
  }
  double setpoint(std::size_t axis) {
    std::lock_guard<std::mutex> lock(m_);
    return rig_.in.command.setpoint[axis];
  }
  /// Waits (up to 5 s) until `n` datagrams have arrived.
  bool wait_received(std::uint64_t n) {
    for (int i = 0; i < 500; ++i) {
      if (cmds_->counters().received >= n) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }
  std::uint64_t count(CommandOutcome o) {
    return cmds_->counters().by_outcome[static_cast<std::size_t>(outcome_slot(o))];
  }
  LcmCommands& cmds() { return *cmds_; }

 private:
  std::unique_ptr<LcmCommands> cmds_;
  test::LinearRig<double> rig_;
  std::mutex m_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

struct Bench {
  TempDir dir;
  CommandKey key = generate_key(21);
  std::string key_file = (dir.path / "command.key").string();
  Bench() {
    std::ofstream(key_file) << key_file_text({key});
    ::chmod(key_file.c_str(), 0600);
  }
  CommandReaderOptions reader(const std::string& counter_file = "") const {
    CommandReaderOptions o;
    o.url = kUrl;
    o.verifier.keys = {key};
    o.verifier.time_window_s = 2.0;
    o.verifier.angle_limit_rad = {30 * kRadPerDeg, 30 * kRadPerDeg, 180 * kRadPerDeg};
    o.verifier.start_wall_us = wall_clock_us() - 1'000'000;
    o.counter_file = counter_file;
    return o;
  }
  std::unique_ptr<OperatorLink> link(const std::string& state = "state") const {
    OperatorOptions o;
    o.url = kUrl;
    o.key_file = key_file;
    o.state_dir = (dir.path / state).string();
    auto l = OperatorLink::open(o);
    EXPECT_TRUE(l) << l.message();
    return l ? std::move(*l) : nullptr;
  }
};

CommandFields request_of(Request r) {
  CommandFields f;
  f.request = static_cast<std::int8_t>(r);
  return f;
}
CommandFields setpoint_deg(double roll) {
  CommandFields f;
  f.set_setpoint = 1;
  f.setpoint = {roll * kRadPerDeg, 0, 0};
  return f;
}

Answer ask(OperatorLink& op, const CommandFields& f) {
  const Result<Answer> a = op.request(f, 3.0, 0.25);
  EXPECT_TRUE(a) << a.message();
  return a ? *a : Answer{};
}

TEST(CommandLink, TheOperatorArmsSteersAndDisarmsEachAnswered) {
  Bench b;
  Firmware fw(b.reader());
  auto op = b.link();
  ASSERT_TRUE(op);
  // No heartbeat before the arm: the interlock refuses it, and the answer says why.
  Answer a = ask(*op, request_of(Request::arm));
  ASSERT_TRUE(a.received);
  EXPECT_TRUE(a.authenticated);
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.outcome, loop_outcome(Reason::operator_lost)) << answer_text(a);
  EXPECT_EQ(answer_exit(a), kExitRefused);
  a = ask(*op, CommandFields{});  // a heartbeat
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_EQ(a.outcome, CommandOutcome::applied);
  a = ask(*op, request_of(Request::arm));
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_EQ(a.outcome, loop_outcome(Reason::arm_command));
  EXPECT_EQ(a.state, LoopState::arming);
  EXPECT_EQ(answer_exit(a), kExitAccepted);
  a = ask(*op, setpoint_deg(5));
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_NEAR(fw.setpoint(0), 5 * kRadPerDeg, 1e-12);
  a = ask(*op, setpoint_deg(1000));
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.outcome, CommandOutcome::setpoint_out_of_range) << answer_text(a);
  EXPECT_NEAR(fw.setpoint(0), 5 * kRadPerDeg, 1e-12) << "refused, not clamped";
  a = ask(*op, request_of(Request::disarm));
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_EQ(a.outcome, loop_outcome(Reason::disarm_command));
  EXPECT_EQ(fw.state(), LoopState::disarmed);
  a = ask(*op, request_of(Request::disarm));
  EXPECT_EQ(a.outcome, CommandOutcome::already_disarmed) << answer_text(a);
  const LcmCommandCounters c = fw.cmds().counters();
  EXPECT_EQ(c.accepted_by_kind[static_cast<std::size_t>(CommandKind::arm)], 1U);
  EXPECT_EQ(c.accepted_by_kind[static_cast<std::size_t>(CommandKind::disarm)], 2U);
  EXPECT_EQ(c.accepted_by_kind[static_cast<std::size_t>(CommandKind::setpoint)], 1U);
  EXPECT_GE(c.answers_sent, 7U);
}

TEST(CommandLink, ForgedUnsignedAndReplayedDatagramsAreRefusedAndCounted) {
  Bench b;
  Firmware fw(b.reader());
  lcm::LCM raw(kUrl);
  ASSERT_TRUE(raw.good());
  std::vector<lqdg_lcm::event_t> events;
  struct EventSink {
    std::vector<lqdg_lcm::event_t>* out;
    void on(const lcm::ReceiveBuffer*, const std::string&, const lqdg_lcm::event_t* e) {
      out->push_back(*e);
    }
  } sink{&events};
  ASSERT_NE(raw.subscribe("LQDG_EVENT", &EventSink::on, &sink), nullptr);
  CommandFields f = request_of(Request::arm);
  f.key_id = b.key.id;
  f.sender = 4242;
  f.counter = 10;
  f.utime = wall_clock_us();
  const auto genuine = encode_command(f, "LQDG_COMMAND", &b.key);
  const auto unsigned_copy = encode_command(f, "LQDG_COMMAND", nullptr);
  CommandKey forger = generate_key(b.key.id);  // the right id, the wrong key
  f.counter = 11;
  const auto forged = encode_command(f, "LQDG_COMMAND", &forger);
  const auto send = [&raw](const std::vector<std::uint8_t>& d) {
    ASSERT_EQ(raw.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size())), 0);
    std::this_thread::sleep_for(5ms);
  };
  send(genuine);
  for (int i = 0; i < 3; ++i) send(genuine);  // one capture replayed three times
  send(unsigned_copy);
  send(forged);
  ASSERT_TRUE(fw.wait_received(6));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(fw.count(CommandOutcome::replay), 3U);
  EXPECT_EQ(fw.count(CommandOutcome::no_mac), 1U);
  EXPECT_EQ(fw.count(CommandOutcome::bad_mac), 1U);
  // Each refusal is on LQDG_EVENT too, by name, beside the loop's events.
  for (int i = 0; i < 100 && events.size() < 5; ++i) raw.handleTimeout(20);
  std::map<std::string, int> by_name;
  for (const lqdg_lcm::event_t& e : events) {
    if (e.kind != kCommandRefusalKind) continue;
    EXPECT_EQ(e.kind_name, "command_refusal");
    EXPECT_EQ(e.step, -1);
    EXPECT_EQ(e.from_name, "DISARMED");
    EXPECT_EQ(e.reason_name, to_string(static_cast<CommandOutcome>(e.reason)));
    ++by_name[e.reason_name];
  }
  EXPECT_EQ(by_name["replay"], 3);
  EXPECT_EQ(by_name["no_mac"], 1);
  EXPECT_EQ(by_name["bad_mac"], 1);
  EXPECT_EQ(fw.cmds().counters().refusal_events, 5U);
  // The genuine one reached the loop once (refused there: no heartbeat before it).
  EXPECT_EQ(fw.count(loop_outcome(Reason::operator_lost)), 1U);
  EXPECT_EQ(fw.state(), LoopState::disarmed);
}

TEST(CommandLink, ADisarmWinsOverAnArmReceivedBeforeItInTheSameStep) {
  Bench b;
  Firmware fw(b.reader(), false);  // stepped by hand
  auto op = b.link();
  ASSERT_TRUE(op);
  std::map<std::uint64_t, Answer> answers;
  op->on_answer = [&](std::uint64_t c, const Answer& a) { answers[c] = a; };
  const auto hb = op->send(CommandFields{});
  const auto arm = op->send(request_of(Request::arm));
  const auto disarm = op->send(request_of(Request::disarm));
  ASSERT_TRUE(hb && arm && disarm);
  ASSERT_TRUE(fw.wait_received(3));
  fw.step();
  for (int i = 0; i < 100 && answers.size() < 3; ++i) op->pump(20);
  ASSERT_EQ(answers.size(), 3U);
  EXPECT_EQ(answers[*hb].outcome, CommandOutcome::applied);
  EXPECT_EQ(answers[*arm].outcome, CommandOutcome::superseded) << answer_text(answers[*arm]);
  EXPECT_FALSE(answers[*arm].accepted);
  EXPECT_EQ(answers[*disarm].outcome, CommandOutcome::already_disarmed);
  for (int i = 0; i < 10; ++i) fw.step();
  EXPECT_EQ(fw.state(), LoopState::disarmed) << "the arm never acted";
}

TEST(CommandLink, AFloodIsRateLimitedTheQueueBoundedAndADisarmStillGetsThrough) {
  Bench b;
  CommandReaderOptions o = b.reader();
  o.max_rate_hz = 40;
  Firmware fw(std::move(o), false);
  lcm::LCM raw(kUrl);
  CommandFields f;
  f.key_id = b.key.id;
  f.sender = 77;
  f.utime = wall_clock_us();
  for (std::uint64_t i = 1; i <= 200; ++i) {
    f.counter = i;
    const auto d = encode_command(f, "LQDG_COMMAND", &b.key);
    raw.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size()));
  }
  f.counter = 1000;
  f.request = static_cast<std::int8_t>(Request::disarm);
  const auto d = encode_command(f, "LQDG_COMMAND", &b.key);
  raw.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size()));
  ASSERT_TRUE(fw.wait_received(201)) << counters_json(fw.cmds().counters());
  std::this_thread::sleep_for(50ms);
  const std::uint64_t limited = fw.count(CommandOutcome::rate_limited);
  EXPECT_GE(limited, 150U) << "a burst of 40, a few more as the budget refills";
  EXPECT_LE(limited, 161U);
  // The disarm was over the budget too, and checked anyway: it is latched for the next step.
  int taken = 0;
  OperatorCommand<double> cmd{};
  taken = fw.cmds().poll(cmd);
  EXPECT_EQ(cmd.request, Request::disarm);
  EXPECT_EQ(taken, 1 + LcmCommands::kMaxPerStep) << "the disarm and at most 16 queued ones";
  fw.cmds().report(LoopEvent{}, LoopState::disarmed);
}

TEST(CommandLink, TheQueueToTheLoopIsBoundedAndSaysSo) {
  Bench b;
  CommandReaderOptions o = b.reader();
  o.max_rate_hz = 10000;
  Firmware fw(std::move(o), false);
  lcm::LCM raw(kUrl);
  CommandFields f;
  f.key_id = b.key.id;
  f.sender = 78;
  f.utime = wall_clock_us();
  for (std::uint64_t i = 1; i <= 80; ++i) {
    f.counter = i;
    const auto d = encode_command(f, "LQDG_COMMAND", &b.key);
    raw.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size()));
  }
  ASSERT_TRUE(fw.wait_received(80)) << counters_json(fw.cmds().counters());
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(fw.count(CommandOutcome::queue_full), 16U);
}

TEST(CommandLink, TheCounterFileCarriesTheReplayGuardAcrossARestart) {
  Bench b;
  const std::string file = (b.dir.path / "command-counters").string();
  lcm::LCM raw(kUrl);
  CommandFields f;
  f.key_id = b.key.id;
  f.sender = 99;
  f.counter = 5;
  f.utime = wall_clock_us();
  const auto captured = encode_command(f, "LQDG_COMMAND", &b.key);
  {
    Firmware fw(b.reader(file));
    raw.publish("LQDG_COMMAND", captured.data(), static_cast<unsigned>(captured.size()));
    ASSERT_TRUE(fw.wait_received(1));
    std::this_thread::sleep_for(50ms);
    EXPECT_EQ(fw.count(CommandOutcome::applied), 1U);
  }  // stopped: the file is written a last time
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(std::to_string(b.key.id) + " 99 5 "), std::string::npos) << text;
  Firmware again(b.reader(file));
  raw.publish("LQDG_COMMAND", captured.data(), static_cast<unsigned>(captured.size()));
  ASSERT_TRUE(again.wait_received(1));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(again.count(CommandOutcome::replay), 1U);
  EXPECT_EQ(again.count(CommandOutcome::applied), 0U);
}

TEST(CommandLink, ABadOrUnwritableCounterFileIsRefusedAtStart) {
  Bench b;
  const std::string bad = (b.dir.path / "bad-counters").string();
  std::ofstream(bad) << "not a counter file\n";
  auto r = LcmCommands::open(b.reader(bad));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message().rfind(kBadCounterFile, 0), 0U) << r.message();
  r = LcmCommands::open(b.reader((b.dir.path / "no-such-dir" / "c").string()));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("--counter-file"), std::string::npos) << r.message();
}

TEST(CommandLink, TheOperatorTrustsOnlyAuthenticatedAcceptances) {
  Bench b;
  auto op = b.link();  // no firmware at all
  ASSERT_TRUE(op);
  int answers = 0;
  op->on_answer = [&](std::uint64_t, const Answer&) { ++answers; };
  const auto c = op->send(CommandFields{});
  ASSERT_TRUE(c);
  lcm::LCM raw(kUrl);
  AckFields a;
  a.t_us = wall_clock_us();
  a.key_id = op->key_id();
  a.sender = op->sender();
  a.counter = *c;
  a.accepted = true;
  a.reason_name = "applied";
  const auto unsigned_ack = encode_ack(a, "LQDG_COMMAND_ACK", nullptr);
  CommandKey other = generate_key(b.key.id);
  const auto forged_ack = encode_ack(a, "LQDG_COMMAND_ACK", &other);
  raw.publish("LQDG_COMMAND_ACK", unsigned_ack.data(), static_cast<unsigned>(unsigned_ack.size()));
  raw.publish("LQDG_COMMAND_ACK", forged_ack.data(), static_cast<unsigned>(forged_ack.size()));
  for (int i = 0; i < 20; ++i) op->pump(10);
  EXPECT_EQ(answers, 0);
  EXPECT_EQ(op->unauthenticated_accepts(), 2U);
  // The genuine one, signed with the key, is taken.
  const auto real_ack = encode_ack(a, "LQDG_COMMAND_ACK", &b.key);
  raw.publish("LQDG_COMMAND_ACK", real_ack.data(), static_cast<unsigned>(real_ack.size()));
  for (int i = 0; i < 20 && answers == 0; ++i) op->pump(10);
  EXPECT_EQ(answers, 1);
  // Nobody answers at all: exit status 3.
  const Result<Answer> none = op->request(CommandFields{}, 0.3, 0.1);
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->received);
  EXPECT_EQ(answer_exit(*none), kExitNoAnswer);
}

TEST(CommandLink, TwoToolsOfOneOperatorNeverReuseACounter) {
  Bench b;
  Firmware fw(b.reader());
  auto hold = b.link();
  auto cmd = b.link();  // the same user: the same state directory and sender
  ASSERT_TRUE(hold && cmd);
  EXPECT_EQ(hold->sender(), cmd->sender());
  std::uint64_t last = 0;
  for (int i = 0; i < 20; ++i) {
    const auto c = (i % 2 == 0 ? hold : cmd)->send(CommandFields{});
    ASSERT_TRUE(c) << c.message();
    EXPECT_GT(*c, last);
    last = *c;
  }
  ASSERT_TRUE(fw.wait_received(20));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(fw.count(CommandOutcome::replay), 0U);
  EXPECT_EQ(fw.count(CommandOutcome::applied), 20U);
}

// While the loop does not answer (paused here; a flood's effect on the answers), lqdg-cmd
// resends: a heartbeat as the same bytes (the copies are replays, it acts once), a disarm as
// new disarms (each one obeyed: disarms are idempotent), so a lost answer cannot leave the
// operator with nothing but `replay` answers to a disarm.
TEST(CommandLink, UnansweredResendsAreCopiesExceptADisarmWhichIsSentAnew) {
  Bench b;
  Firmware fw(b.reader(), false);
  auto op = b.link();
  ASSERT_TRUE(op);
  const auto later = [&fw] {
    std::this_thread::sleep_for(700ms);
    fw.start();
  };
  std::thread t1(later);
  Answer a = ask(*op, CommandFields{});
  t1.join();
  EXPECT_TRUE(a.accepted) << answer_text(a);
  fw.pause();
  LcmCommandCounters c = fw.cmds().counters();
  EXPECT_EQ(c.accepted_by_kind[static_cast<std::size_t>(CommandKind::heartbeat)], 1U);
  const std::uint64_t replays = fw.count(CommandOutcome::replay);
  EXPECT_GE(replays, 1U) << "the heartbeat's copies";

  std::thread t2(later);
  a = ask(*op, request_of(Request::disarm));
  t2.join();
  EXPECT_TRUE(a.accepted) << answer_text(a);
  fw.pause();
  std::this_thread::sleep_for(50ms);
  c = fw.cmds().counters();
  EXPECT_GE(c.accepted_by_kind[static_cast<std::size_t>(CommandKind::disarm)], 2U)
      << "each resend a new disarm: " << counters_json(c);
  EXPECT_EQ(fw.count(CommandOutcome::replay), replays) << "no disarm was a copy";
}

// ---- a hostile stream (issue 15: memory bounded by configuration, not by input) -------------

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LQDG_TEST_UNDER_ASAN 1
#endif
#endif

/// Peak resident set of this process (VmHWM in /proc/self/status), KiB.
long vm_hwm_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// The firmware's reader (the real LcmCommands, over udpm) under a flood of every kind of bad
// datagram, as fast as one sender on the loopback can send them, for several seconds: garbage,
// truncated commands, datagrams near UDP's 64 KiB, another LCM type, unsigned commands,
// unknown keys, and commands under the operator's key id with a wrong MAC (fake disarms among
// them, which the reader always checks). Checked: the peak RSS grows by less than liblcm's
// backlog can hold (LcmCommands::kLcmQueueCapacity datagrams of at most 64 KiB: 32 MiB) plus
// slack, and no more in the second half of the flood than in the first (bounded by the
// configuration, not by the input); every datagram the reader received is refused and counted
// under its reason; the operator's authenticated commands take effect right after.
TEST(CommandReaderHostile, AFloodOfBadDatagramsKeepsMemoryBoundedIsCountedAndTheOperatorStillCommands) {
  Bench b;
  Firmware fw(b.reader());
  // The reader's socket asks for the larger kernel buffer, up to what the kernel allows.
  const std::size_t asked = std::min(LcmCommands::kRecvBufBytes, kernel_rmem_max());
  ASSERT_GT(asked, 0U) << "/proc/sys/net/core/rmem_max";
  EXPECT_EQ(fw.cmds().subscribed_url(), std::string(kUrl) + "&recv_buf_size=" + std::to_string(asked));
  auto op = b.link();
  ASSERT_TRUE(op);
  ASSERT_TRUE(ask(*op, CommandFields{}).accepted) << "the link works before the flood";

  // Every datagram built before the baseline, so that the sender adds nothing to the peak.
  enum Class { garbage, truncated, near_64k, other_type, unsigned_cmd, unknown_key, bad_mac, kClasses };
  const char* const names[kClasses] = {"garbage", "truncated", "near 64 KiB", "another type",
                                       "unsigned", "unknown key", "bad MAC"};
  std::mt19937_64 rng(15);
  std::vector<std::vector<std::uint8_t>> pool[kClasses];
  const CommandKey stranger = generate_key(b.key.id + 1);
  for (int i = 0; i < 64; ++i) {
    CommandFields f;
    f.key_id = b.key.id;
    f.sender = 1000 + static_cast<std::uint32_t>(i);
    f.counter = 1 + rng() % 1000000;
    f.utime = wall_clock_us();
    f.request = static_cast<std::int8_t>(i % 4);  // a quarter are (fake) disarms
    std::vector<std::uint8_t> junk(rng() % 1400);
    for (auto& x : junk) x = static_cast<std::uint8_t>(rng());
    pool[garbage].push_back(junk);
    std::vector<std::uint8_t> cut = encode_command(f, "LQDG_COMMAND", &b.key);
    cut.resize(rng() % cut.size());
    pool[truncated].push_back(cut);
    pool[near_64k].push_back(std::vector<std::uint8_t>(65000 + rng() % 400, 0x5a));
    lqdg_lcm::event_t e{};
    e.kind_name = "arm";
    std::vector<std::uint8_t> ev(static_cast<std::size_t>(e.getEncodedSize()));
    e.encode(ev.data(), 0, static_cast<int>(ev.size()));
    pool[other_type].push_back(ev);
    pool[unsigned_cmd].push_back(encode_command(f, "LQDG_COMMAND", nullptr));
    CommandFields g = f;
    g.key_id = stranger.id;
    pool[unknown_key].push_back(encode_command(g, "LQDG_COMMAND", &stranger));
    std::vector<std::uint8_t> forged = encode_command(f, "LQDG_COMMAND", &b.key);
    forged[forged.size() - 1 - rng() % 32] ^= 0x01;  // one bit of the MAC
    pool[bad_mac].push_back(forged);
  }
  lcm::LCM raw(kUrl);
  ASSERT_TRUE(raw.good());
  const LcmCommandCounters before = fw.cmds().counters();
  const long hwm0 = vm_hwm_kib();
  ASSERT_GT(hwm0, 0);

  std::array<std::uint64_t, kClasses> sent{};
  const auto flood = [&](double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    std::uint64_t i = 0;
    while (std::chrono::steady_clock::now() < end) {
      for (int k = 0; k < 64; ++k, ++i) {
        const int c = static_cast<int>(i % kClasses);
        const auto& d = pool[c][(i / kClasses) % 64];
        if (raw.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size())) == 0) ++sent[static_cast<std::size_t>(c)];
      }
    }
  };
  flood(2.5);
  const long hwm_half = vm_hwm_kib();
  flood(2.5);
  // Until the reader has taken what reached it.
  std::uint64_t last = 0;
  for (int i = 0; i < 100; ++i) {
    std::this_thread::sleep_for(50ms);
    const std::uint64_t r = fw.cmds().counters().received;
    if (r == last) break;
    last = r;
  }
  const long hwm1 = vm_hwm_kib();
  const LcmCommandCounters c = fw.cmds().counters();
  const auto delta = [&](CommandOutcome o) {
    const auto i = static_cast<std::size_t>(outcome_slot(o));
    return c.by_outcome[i] - before.by_outcome[i];
  };
  std::uint64_t total_sent = 0;
  std::string report;
  for (int k = 0; k < kClasses; ++k) {
    total_sent += sent[static_cast<std::size_t>(k)];
    report += format("%s%s %llu", k ? ", " : "sent: ", names[k],
                     static_cast<unsigned long long>(sent[static_cast<std::size_t>(k)]));
  }
  const std::uint64_t received = c.received - before.received;
  report += format("; received %llu (%.1f %%); refused by reason %s; peak RSS +%ld KiB (+%ld KiB in "
                   "the first half, +%ld KiB in the second)",
                   static_cast<unsigned long long>(received),
                   100.0 * static_cast<double>(received) / static_cast<double>(total_sent),
                   counters_json(c).c_str(), hwm1 - hwm0, hwm_half - hwm0, hwm1 - hwm_half);
  std::printf("%s\n", report.c_str());
  RecordProperty("flood", report);
  RecordProperty("peak_rss_growth_kib", static_cast<int>(hwm1 - hwm0));

  // Every datagram that reached the reader was refused, under its reason.
  EXPECT_EQ(c.accepted, before.accepted) << report;
  EXPECT_EQ(c.refused - before.refused, received) << report;
  EXPECT_LE(received, total_sent);
  EXPECT_GT(received, total_sent / 20) << "the reader took part in the flood: " << report;
  const std::uint64_t undecodable = delta(CommandOutcome::undecodable);
  EXPECT_GT(delta(CommandOutcome::oversized), 0U) << report;
  EXPECT_LE(delta(CommandOutcome::oversized), sent[near_64k] + sent[garbage]) << "garbage over 128 bytes too";
  EXPECT_GT(undecodable, 0U) << report;
  EXPECT_LE(undecodable, sent[garbage] + sent[truncated] + sent[other_type]);
  EXPECT_GT(delta(CommandOutcome::no_mac), 0U) << report;
  EXPECT_LE(delta(CommandOutcome::no_mac), sent[unsigned_cmd]);
  EXPECT_GT(delta(CommandOutcome::unknown_key), 0U) << report;
  EXPECT_LE(delta(CommandOutcome::unknown_key), sent[unknown_key]);
  EXPECT_GT(delta(CommandOutcome::bad_mac), 0U) << report;
  EXPECT_LE(delta(CommandOutcome::bad_mac) + delta(CommandOutcome::rate_limited), sent[bad_mac]);
  EXPECT_EQ(undecodable + delta(CommandOutcome::oversized) + delta(CommandOutcome::no_mac) +
                delta(CommandOutcome::unknown_key) + delta(CommandOutcome::bad_mac) +
                delta(CommandOutcome::rate_limited),
            received)
      << "no other reason: " << report;
  EXPECT_LE(c.answers_sent - before.answers_sent, 200U) << "answers bounded per second";

#if !defined(LQDG_TEST_UNDER_ASAN) && !defined(__SANITIZE_ADDRESS__)
  // liblcm holds at most kLcmQueueCapacity datagrams for the reader, each at its own size (at
  // most 64 KiB) in its ring buffer, which grows by half when full and frees the old one once
  // it is drained: 32 MiB of backlog, twice that while a ring is replaced, and 8 MiB for the
  // rest (the test's own LCM instances receive the flood too, and drop it unqueued). Under
  // ASan the peak measures the sanitizer's quarantine of freed blocks instead: there the
  // counts above are the check.
  constexpr long kBacklogKiB = LcmCommands::kLcmQueueCapacity * 64L;
  EXPECT_LT(hwm1 - hwm0, 2 * kBacklogKiB + 8 * 1024) << report;
  EXPECT_LT(hwm1 - hwm_half, kBacklogKiB + 4 * 1024)
      << "the second half of the flood must not need more than the backlog: " << report;
#endif

  // The operator's authenticated commands take effect right after.
  Answer a = ask(*op, setpoint_deg(7));
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_NEAR(fw.setpoint(0), 7 * kRadPerDeg, 1e-12);
  a = ask(*op, request_of(Request::disarm));
  EXPECT_TRUE(a.accepted) << answer_text(a);
  EXPECT_EQ(a.outcome, CommandOutcome::already_disarmed);
}

}  // namespace
}  // namespace lqdg::host
