// The LCM telemetry publisher (src/telemetry_lcm.cpp) over the in-process memq:// provider.
// memq delivers only to the lcm_t that published (one queue per instance), so the subscriber
// here and the publisher share one lcm::LCM (LcmTelemetry's non-owning constructor).
//   - every telemetry, event and truth record arrives, decoded field for field, in order;
//   - a burst that overflows the queue: what is missing is exactly what was counted dropped;
//   - the 1 Hz and the final stats; records after stop() are dropped, not sent;
//   - publish() allocates nothing on the calling thread;
//   - malformed or unopenable URLs give an error with the reason, not a crash.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lcm/lcm_records.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

// Every operator new call on a thread is counted (alloc_counter.hpp).
#include "support/alloc_counter.hpp"

namespace {

using lqdg::host::LcmTelemetry;
using lqdg_test::make_telemetry;
using lqdg_test::make_truth;

// Subscribed with subscribeFunction (plain function + context), not the member-function
// subscribe(): LCM 1.3's member-function dispatch, (handler->*method)(...), is miscompiled by
// GCC 12 under -fsanitize=vptr (part of UBSan) and crashes; docs/telemetry.md has the details.
struct Collector {
  std::vector<lqdg_lcm::telemetry_t> telemetry;
  std::vector<lqdg_lcm::event_t> events;
  std::vector<lqdg_lcm::sil_truth_t> truth;
  std::vector<lqdg_lcm::stats_t> stats;

  static void on_telemetry(const lcm::ReceiveBuffer*, const std::string&,
                           const lqdg_lcm::telemetry_t* m, Collector* c) {
    c->telemetry.push_back(*m);
  }
  static void on_event(const lcm::ReceiveBuffer*, const std::string&, const lqdg_lcm::event_t* m,
                       Collector* c) {
    c->events.push_back(*m);
  }
  static void on_truth(const lcm::ReceiveBuffer*, const std::string&,
                       const lqdg_lcm::sil_truth_t* m, Collector* c) {
    c->truth.push_back(*m);
  }
  static void on_stats(const lcm::ReceiveBuffer*, const std::string&, const lqdg_lcm::stats_t* m,
                       Collector* c) {
    c->stats.push_back(*m);
  }

  void subscribe(lcm::LCM& lcm, const std::string& prefix = "LQDG_") {
    constexpr int kUnbounded = 1'000'000;  // the default (30) would drop a burst
    lcm.subscribeFunction(prefix + "TELEMETRY", &Collector::on_telemetry, this)
        ->setQueueCapacity(kUnbounded);
    lcm.subscribeFunction(prefix + "EVENT", &Collector::on_event, this)
        ->setQueueCapacity(kUnbounded);
    lcm.subscribeFunction(prefix + "SIL_TRUTH", &Collector::on_truth, this)
        ->setQueueCapacity(kUnbounded);
    lcm.subscribeFunction(prefix + "STATS", &Collector::on_stats, this)
        ->setQueueCapacity(kUnbounded);
  }

  /// Handles until nothing has arrived for `quiet_ms` (all published messages are queued
  /// already when this is called after stop()).
  void pump(lcm::LCM& lcm, int quiet_ms = 200) {
    while (lcm.handleTimeout(quiet_ms) > 0) {
    }
  }
};

std::size_t events_in(std::uint32_t first, std::uint32_t count) {
  std::size_t n = 0;
  for (std::uint32_t i = first; i < first + count; ++i) {
    n += make_telemetry(i).event.kind != lqdg::LoopEvent::Kind::none ? 1 : 0;
  }
  return n;
}

TEST(TelemetryLcm, MemqDeliversEveryRecordFieldForField) {
  constexpr std::uint32_t kRecords = 300;  // telemetry + truth: 600 < the queue's 1024
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Collector c;
  c.subscribe(lcm);
  auto attached = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(attached.ok()) << attached.message();
  LcmTelemetry& pub = **attached;
  for (std::uint32_t i = 0; i < kRecords; ++i) {
    pub.publish(make_telemetry(i));
    EXPECT_TRUE(pub.publish_truth(make_truth(i)));
  }
  pub.stop();
  c.pump(lcm);

  // The records never enter ARMED (their transitions go to FAILSAFE): armed_us stays -1.
  const lqdg_test::Flight flight{pub.flight_id(), -1};
  EXPECT_GT(flight.flight_id, 0);
  ASSERT_EQ(c.telemetry.size(), kRecords);
  for (std::uint32_t i = 0; i < kRecords; ++i) {
    EXPECT_EQ(lqdg_test::diff(c.telemetry[i], make_telemetry(i), 0, &flight), "")
        << "telemetry " << i;
  }
  ASSERT_EQ(c.truth.size(), kRecords);
  for (std::uint32_t i = 0; i < kRecords; ++i) {
    EXPECT_EQ(lqdg_test::diff(c.truth[i], make_truth(i), &flight), "") << "truth " << i;
  }
  ASSERT_EQ(c.events.size(), events_in(0, kRecords));
  std::size_t e = 0;
  for (std::uint32_t i = 0; i < kRecords; ++i) {
    const lqdg::Telemetry<double> t = make_telemetry(i);
    if (t.event.kind == lqdg::LoopEvent::Kind::none) continue;
    EXPECT_EQ(lqdg_test::diff(c.events[e++], t, &flight), "") << "event of record " << i;
  }
  EXPECT_EQ(c.events[1].reason_name, "failsafe_latched");
  EXPECT_EQ(c.events[1].kind_name, "refusal");

  // The final stats carry the totals.
  ASSERT_FALSE(c.stats.empty());
  const lqdg_lcm::stats_t& s = c.stats.back();
  EXPECT_EQ(s.records_pushed, 2 * kRecords);
  EXPECT_EQ(s.records_dropped, 0);
  EXPECT_EQ(s.records_published, 2 * kRecords);
  EXPECT_EQ(s.telemetry_published, kRecords);
  EXPECT_EQ(s.truth_published, kRecords);
  EXPECT_EQ(s.events_published, static_cast<std::int64_t>(events_in(0, kRecords)));
  EXPECT_EQ(s.publish_errors, 0);
  EXPECT_EQ(s.queue_capacity, static_cast<std::int32_t>(LcmTelemetry::kQueueCapacity));
  EXPECT_GE(s.queue_high_water, 1);
  EXPECT_LE(s.queue_high_water, 2 * static_cast<std::int32_t>(kRecords));

  const lqdg::host::LcmTelemetryCounters k = pub.counters();
  EXPECT_EQ(k.pushed, 2U * kRecords);
  EXPECT_EQ(k.dropped, 0U);
  EXPECT_EQ(k.published, 2U * kRecords);
  EXPECT_EQ(pub.published(), 2U * kRecords);
  EXPECT_EQ(k.events_published, events_in(0, kRecords));
  EXPECT_EQ(k.stats_published, c.stats.size());
  EXPECT_EQ(k.publish_errors, 0U);
}

// LQDG_STATS carries the loop timing it was given (lqdg-fw's), and zeros without one.
TEST(TelemetryLcm, StatsCarryTheLoopTiming) {
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  auto timing = std::make_unique<lqdg::host::LoopTiming>();
  // 1000 wake-ups: 990 at 20 µs, 9 at 300 µs, 1 at 5 ms; steps all 7 µs.
  for (int i = 0; i < 990; ++i) timing->wake.record(20'000);
  for (int i = 0; i < 9; ++i) timing->wake.record(300'000);
  timing->wake.record(5'000'000);
  for (int i = 0; i < 1000; ++i) timing->step.record(7'000);
  timing->overruns.store(1);
  pub.set_loop_timing(timing.get());
  pub.stop();
  c.pump(lcm);
  ASSERT_FALSE(c.stats.empty());
  const lqdg_lcm::stats_t& s = c.stats.back();
  EXPECT_EQ(s.loop_steps, 1000);
  EXPECT_EQ(s.loop_overruns, 1);
  // Percentiles are the upper edges of their bins: the value, at most 1/256 above it.
  EXPECT_GE(s.wake_p50_us, 20.0F);
  EXPECT_NEAR(s.wake_p50_us, 20.0F, 20.0F / 256.0F);
  EXPECT_GE(s.wake_p99_us, 20.0F);  // the 990th of 1000
  EXPECT_NEAR(s.wake_p99_us, 20.0F, 20.0F / 256.0F);
  EXPECT_GE(s.wake_p999_us, 300.0F);  // the 999th: a 300 µs one
  EXPECT_NEAR(s.wake_p999_us, 300.0F, 300.0F / 256.0F);
  EXPECT_FLOAT_EQ(s.wake_max_us, 5000.0F);
  EXPECT_NEAR(s.step_p50_us, 7.0F, 7.0F / 256.0F);
  EXPECT_GE(s.step_p50_us, 7.0F);
  EXPECT_FLOAT_EQ(s.step_max_us, 7.0F);
}

TEST(TelemetryLcm, StatsWithoutALoopHaveZeroTiming) {
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  (*pub_owner)->stop();
  c.pump(lcm);
  ASSERT_FALSE(c.stats.empty());
  const lqdg_lcm::stats_t& s = c.stats.back();
  EXPECT_EQ(s.loop_steps, 0);
  EXPECT_EQ(s.wake_max_us, 0.0F);
  EXPECT_EQ(s.step_p99_us, 0.0F);
}

TEST(TelemetryLcm, ChannelPrefixIsApplied) {
  lcm::LCM lcm("memq://");
  Collector mine, theirs;
  mine.subscribe(lcm, "RIG2_");
  theirs.subscribe(lcm, "LQDG_");
  auto pub_owner = LcmTelemetry::attach(lcm, "RIG2_");
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  EXPECT_EQ(pub.channel_telemetry(), "RIG2_TELEMETRY");
  EXPECT_EQ(pub.channel_event(), "RIG2_EVENT");
  EXPECT_EQ(pub.channel_truth(), "RIG2_SIL_TRUTH");
  EXPECT_EQ(pub.channel_stats(), "RIG2_STATS");
  pub.publish(make_telemetry(3));  // carries an event
  (void)pub.publish_truth(make_truth(3));
  pub.stop();
  mine.pump(lcm);
  EXPECT_EQ(mine.telemetry.size(), 1U);
  EXPECT_EQ(mine.events.size(), 1U);
  EXPECT_EQ(mine.truth.size(), 1U);
  EXPECT_EQ(mine.stats.size(), 1U);
  EXPECT_TRUE(theirs.telemetry.empty() && theirs.events.empty() && theirs.truth.empty() &&
              theirs.stats.empty());
}

// A burst far faster than the drain thread can publish overflows the queue: nothing blocks,
// the received steps strictly increase, the missing steps are exactly as many as the drops
// counted, and dropped_records in the messages never decreases and ends at that count.
TEST(TelemetryLcm, OverflowDropsAreCountedAndAccountedFor) {
  constexpr std::uint32_t kOffered = 6 * static_cast<std::uint32_t>(LcmTelemetry::kQueueCapacity);
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  for (std::uint32_t i = 0; i < kOffered; ++i) pub.publish(make_telemetry(i));
  pub.stop();
  c.pump(lcm);

  const lqdg::host::LcmTelemetryCounters k = pub.counters();
  EXPECT_GT(k.dropped, 0U) << "the burst did not overflow the queue";
  EXPECT_EQ(k.pushed + k.dropped, kOffered);
  EXPECT_EQ(k.published, k.pushed);
  EXPECT_EQ(k.high_water, LcmTelemetry::kQueueCapacity);
  ASSERT_EQ(c.telemetry.size(), k.pushed);
  std::int64_t last_step = -1, last_dropped = 0, missing = 0;
  bool increasing = true, dropped_monotonic = true, fields_ok = true;
  for (const lqdg_lcm::telemetry_t& m : c.telemetry) {
    increasing = increasing && m.step > last_step;
    missing += m.step - last_step - 1;
    dropped_monotonic = dropped_monotonic && m.dropped_records >= last_dropped;
    fields_ok = fields_ok &&
                lqdg_test::diff(m, make_telemetry(static_cast<std::uint32_t>(m.step)),
                                m.dropped_records)
                    .empty();
    last_step = m.step;
    last_dropped = m.dropped_records;
  }
  missing += static_cast<std::int64_t>(kOffered) - 1 - last_step;
  EXPECT_TRUE(increasing);
  EXPECT_TRUE(dropped_monotonic);
  EXPECT_TRUE(fields_ok);
  EXPECT_EQ(missing, static_cast<std::int64_t>(k.dropped));
  EXPECT_LE(last_dropped, static_cast<std::int64_t>(k.dropped));
  ASSERT_FALSE(c.stats.empty());
  EXPECT_EQ(c.stats.back().records_dropped, static_cast<std::int64_t>(k.dropped));
  EXPECT_EQ(c.stats.back().queue_high_water,
            static_cast<std::int32_t>(LcmTelemetry::kQueueCapacity));
}

TEST(TelemetryLcm, StatsArriveOnceASecondWhileRunning) {
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  pub.publish(make_telemetry(0));
  const auto t0 = std::chrono::steady_clock::now();
  while (c.stats.empty() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    lcm.handleTimeout(100);
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(c.stats.size(), 1U) << "no periodic stats within 3 s";
  EXPECT_GT(waited, 0.8);  // not before its second is up
  EXPECT_EQ(c.stats[0].records_pushed, 1);
  EXPECT_EQ(c.stats[0].telemetry_published, 1);
  const auto now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  EXPECT_NEAR(static_cast<double>(c.stats[0].wall_us), static_cast<double>(now_us), 5e6);
  // t_us is the loop clock of the newest record, flight_id its flight (not the wall clock).
  EXPECT_EQ(c.stats[0].t_us, static_cast<std::int64_t>(make_telemetry(0).t_us));
  EXPECT_EQ(c.stats[0].flight_id, pub.flight_id());
  pub.stop();
  c.pump(lcm);
  EXPECT_EQ(c.stats.size(), 2U);  // and the final one
}

// Flights: begin_flight() gives the records after it a new, larger flight_id and resets
// armed_us; a transition to ARMED sets armed_us to that step's t_us for it and every later
// record of the flight, truth included (so the SIL CSV's t = (t_us - armed_us) 1e-6 s).
TEST(TelemetryLcm, RecordsCarryTheirFlightAndRelease) {
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  auto arming = [](std::uint32_t i) {
    lqdg::Telemetry<double> t = make_telemetry(i);
    t.event = {lqdg::LoopEvent::Kind::transition, lqdg::LoopState::arming, lqdg::LoopState::armed,
               lqdg::Reason::none};
    t.state = lqdg::LoopState::armed;
    return t;
  };
  auto plain = [](std::uint32_t i) {
    lqdg::Telemetry<double> t = make_telemetry(i);
    t.event = {};
    return t;
  };
  const std::int64_t first = pub.flight_id();
  // Flight 1: steps 0, 1 before the release, 2 arms, 3 after; truth from step 2 on.
  pub.publish(plain(0));
  pub.publish(plain(1));
  pub.publish(arming(2));
  (void)pub.publish_truth(make_truth(2));
  pub.publish(plain(3));
  (void)pub.publish_truth(make_truth(3));
  // Flight 2: the step counter and clock start again, as lqdg-sil's next controller does.
  const std::int64_t second = pub.begin_flight();
  EXPECT_GT(second, first);
  EXPECT_EQ(pub.flight_id(), second);
  pub.publish(plain(0));
  pub.publish(arming(1));
  (void)pub.publish_truth(make_truth(1));
  // A third begun at once still gets a larger id (not the same microsecond).
  const std::int64_t third = pub.begin_flight();
  EXPECT_GT(third, second);
  pub.publish(plain(0));
  pub.stop();
  c.pump(lcm);

  const std::int64_t t2 = static_cast<std::int64_t>(make_telemetry(2).t_us);
  const std::int64_t t1 = static_cast<std::int64_t>(make_telemetry(1).t_us);
  const lqdg_test::Flight f1_before{first, -1}, f1{first, t2}, f2_before{second, -1},
      f2{second, t1}, f3{third, -1};
  ASSERT_EQ(c.telemetry.size(), 7U);
  EXPECT_EQ(lqdg_test::diff(c.telemetry[0], plain(0), 0, &f1_before), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[1], plain(1), 0, &f1_before), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[2], arming(2), 0, &f1), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[3], plain(3), 0, &f1), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[4], plain(0), 0, &f2_before), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[5], arming(1), 0, &f2), "");
  EXPECT_EQ(lqdg_test::diff(c.telemetry[6], plain(0), 0, &f3), "");
  ASSERT_EQ(c.truth.size(), 3U);
  EXPECT_EQ(lqdg_test::diff(c.truth[0], make_truth(2), &f1), "");
  EXPECT_EQ(lqdg_test::diff(c.truth[1], make_truth(3), &f1), "");
  EXPECT_EQ(lqdg_test::diff(c.truth[2], make_truth(1), &f2), "");
  // Truth and telemetry of a step: one clock.
  EXPECT_EQ(c.truth[0].t_us, c.telemetry[2].t_us);
  EXPECT_EQ(c.truth[2].t_us, c.telemetry[5].t_us);
  ASSERT_EQ(c.events.size(), 2U);
  EXPECT_EQ(lqdg_test::diff(c.events[0], arming(2), &f1), "");
  EXPECT_EQ(lqdg_test::diff(c.events[1], arming(1), &f2), "");
  ASSERT_FALSE(c.stats.empty());
  EXPECT_EQ(c.stats.back().flight_id, third);
  EXPECT_EQ(c.stats.back().t_us, static_cast<std::int64_t>(make_telemetry(0).t_us));
}

TEST(TelemetryLcm, RecordsAfterStopAreDroppedNotSent) {
  lcm::LCM lcm("memq://");
  Collector c;
  c.subscribe(lcm);
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  pub.publish(make_telemetry(1));
  pub.stop();
  pub.stop();  // idempotent
  pub.publish(make_telemetry(2));
  EXPECT_FALSE(pub.publish_truth(make_truth(2)));
  c.pump(lcm);
  EXPECT_EQ(c.telemetry.size(), 1U);
  EXPECT_TRUE(c.truth.empty());
  EXPECT_EQ(pub.pushed(), 1U);
  EXPECT_EQ(pub.dropped(), 2U);
  EXPECT_EQ(pub.published(), 1U);
}

TEST(TelemetryLcm, PublishAllocatesNothingOnTheCallingThread) {
  lcm::LCM lcm("memq://");
  auto pub_owner = LcmTelemetry::attach(lcm);
  ASSERT_TRUE(pub_owner.ok()) << pub_owner.message();
  LcmTelemetry& pub = **pub_owner;
  const lqdg::Telemetry<double> t = make_telemetry(5);
  const lqdg::host::SimTruth s = make_truth(5);
  const long before = lqdg_test::thread_allocations();
  for (int i = 0; i < 2000; ++i) {  // overflows too: the drop path allocates nothing either
    pub.publish(t);
    (void)pub.publish_truth(s);
  }
  const long during = lqdg_test::thread_allocations() - before;
  pub.stop();
  EXPECT_EQ(during, 0);
  EXPECT_EQ(pub.pushed() + pub.dropped(), 4000U);
}

TEST(TelemetryLcm, InvalidUrlsGiveTheReasonNotACrash) {
  struct Case {
    const char* url;
    const char* says;
  };
  const Case cases[] = {
      {"239.255.76.67:7667", "has no provider"},
      {"bogus://somewhere", "unknown provider \"bogus\""},
      {"udpm://300.1.2.3:7667", "is not an IPv4 address"},
      {"udpm://10.1.2.3:7667", "is not a multicast address"},
      {"udpm://239.255.76.67:99999", "is not a number from 1 to 65535"},
      {"udpm://239.255.76.67:76x67", "is not a number from 1 to 65535"},
      {"udpm://239.255.76.67:7667?ttl=abc", "ttl \"abc\""},
      {"udpm://239.255.76.67:7667?ttl=256", "ttl \"256\""},
      {"udpm://239.255.76.67:7667?tll=0", "unknown udpm option \"tll\""},
      {"file://", "needs a path"},
      // Well-formed, but liblcm cannot open it (a log to read that does not exist).
      {"file:///nonexistent-dir/none.lcmlog?mode=r", "liblcm could not open"},
  };
  for (const Case& k : cases) {
    const auto t = LcmTelemetry::open(k.url, "LQDG_");
    EXPECT_FALSE(t.ok()) << k.url;
    EXPECT_NE(t.message().find(k.says), std::string::npos) << k.url << " gave: " << t.message();
    // check_url gives the same reason without opening anything (liblcm's own refusals aside).
    if (std::string(k.says) != "liblcm could not open") {
      EXPECT_EQ(LcmTelemetry::check_url(k.url).message(), t.message()) << k.url;
    }
  }
  const auto no_prefix = LcmTelemetry::open("memq://", "");
  EXPECT_FALSE(no_prefix.ok());
  EXPECT_NE(no_prefix.message().find("prefix"), std::string::npos) << no_prefix.message();
  lcm::LCM closed("bogus://x");
  const auto not_open = LcmTelemetry::attach(closed);
  EXPECT_FALSE(not_open.ok());
  EXPECT_NE(not_open.message().find("not open"), std::string::npos) << not_open.message();
}

TEST(TelemetryLcm, ValidUrlsOpen) {
  for (const char* url : {"memq://", "udpm://239.255.76.67:7667?ttl=0",
                          "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152"}) {
    const auto checked = LcmTelemetry::check_url(url);
    EXPECT_TRUE(checked.ok()) << url << ": " << checked.message();
  }
  const auto t = LcmTelemetry::open("memq://", "LQDG_");
  ASSERT_TRUE(t.ok()) << t.message();
  EXPECT_EQ((*t)->url(), "memq://");
  EXPECT_EQ((*t)->prefix(), "LQDG_");
  EXPECT_STREQ(LcmTelemetry::kDefaultUrl, "udpm://239.255.76.67:7667?ttl=0");
}

}  // namespace
