// The recorder's loss counting (src/log_recorder.cpp, lqdg-log record): fed encoded messages as
// they would arrive, it must find exactly the steps missing within each flight and the
// messages the publisher's stats_t counts say it sent but the log does not hold.
#include <gtest/gtest.h>

#include <vector>

#include "lqdg/host/log_recorder.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"

namespace {

using lqdg::host::LossCounter;

template <typename M>
void feed(LossCounter& c, const char* channel, const M& m) {
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  ASSERT_GE(m.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  c.add(channel, buf.data(), buf.size());
}

void telemetry(LossCounter& c, std::int64_t flight, std::int64_t step) {
  lqdg_lcm::telemetry_t m{};
  m.flight_id = flight;
  m.step = step;
  m.t_us = step * 2000;
  feed(c, "LQDG_TELEMETRY", m);
}

void truth(LossCounter& c, std::int64_t flight, std::int64_t step) {
  lqdg_lcm::sil_truth_t m{};
  m.flight_id = flight;
  m.step = step;
  feed(c, "LQDG_SIL_TRUTH", m);
}

void stats(LossCounter& c, std::int64_t telemetry, std::int64_t truth, std::int64_t events) {
  lqdg_lcm::stats_t m{};
  m.telemetry_published = telemetry;
  m.truth_published = truth;
  m.events_published = events;
  feed(c, "LQDG_STATS", m);
}

TEST(LossCounter, CompleteFlightsLoseNothing) {
  LossCounter c;
  for (int f = 1; f <= 2; ++f) {
    for (int s = 0; s < 100; ++s) telemetry(c, f, s);
  }
  EXPECT_EQ(c.lost(), 0);
  const auto& t = c.channels().at("LQDG_TELEMETRY");
  EXPECT_EQ(t.messages, 200);
  EXPECT_EQ(t.flights, 2);
  EXPECT_EQ(t.lost_steps, 0);
  EXPECT_TRUE(t.numbered);
}

TEST(LossCounter, CountsTheStepsMissingWithinAFlight) {
  LossCounter c;
  for (int s = 10; s < 100; ++s) {  // recording began at step 10: not a loss
    if (s != 20 && s != 50 && s != 51 && s != 52) telemetry(c, 7, s);
  }
  for (int s = 0; s < 30; ++s) {
    if (s != 3) truth(c, 7, s);
  }
  const auto& t = c.channels().at("LQDG_TELEMETRY");
  EXPECT_EQ(t.lost_steps, 4);
  EXPECT_EQ(t.first_lost_step, 20);
  EXPECT_EQ(t.first_lost_flight, 7);
  EXPECT_EQ(c.channels().at("LQDG_SIL_TRUTH").lost_steps, 1);
  EXPECT_EQ(c.lost(), 5);
}

TEST(LossCounter, ARepeatedOrLateStepIsNotALossButIsCounted) {
  LossCounter c;
  telemetry(c, 1, 0);
  telemetry(c, 1, 1);
  telemetry(c, 1, 1);
  telemetry(c, 1, 2);
  EXPECT_EQ(c.channels().at("LQDG_TELEMETRY").repeated_steps, 1);
  EXPECT_EQ(c.lost(), 0);
}

TEST(LossCounter, ThePublishersCountsFindLossesTheStepsCannotSee) {
  LossCounter c;
  stats(c, 1000, 500, 3);  // the first report: the baseline
  for (int s = 0; s < 10; ++s) telemetry(c, 1, s);
  lqdg_lcm::event_t e{};
  e.kind_name = "transition";
  feed(c, "LQDG_EVENT", e);  // 1 of the 2 events published
  stats(c, 1012, 500, 5);     // 12 telemetry published, 10 received (2 lost at the end)
  const auto& t = c.channels().at("LQDG_TELEMETRY");
  EXPECT_EQ(t.lost_steps, 0);
  EXPECT_EQ(t.published_between_reports, 12);
  EXPECT_EQ(t.not_received, 2);
  EXPECT_EQ(c.channels().at("LQDG_EVENT").not_received, 1);
  EXPECT_EQ(c.lost(), 3);
}

TEST(LossCounter, APublisherRestartStartsANewAccount) {
  LossCounter c;
  stats(c, 0, 0, 0);
  for (int s = 0; s < 5; ++s) telemetry(c, 1, s);
  stats(c, 5, 0, 0);
  stats(c, 0, 0, 0);  // a new process: counts went back
  for (int s = 0; s < 3; ++s) telemetry(c, 2, s);
  stats(c, 4, 0, 0);  // 4 published, 3 received
  EXPECT_EQ(c.publisher_restarts(), 1);
  EXPECT_EQ(c.channels().at("LQDG_TELEMETRY").published_between_reports, 9);
  EXPECT_EQ(c.channels().at("LQDG_TELEMETRY").not_received, 1);
}

TEST(LossCounter, MessagesOfAnotherTypeAreUndecodableNotLost) {
  LossCounter c;
  const unsigned char junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  c.add("LQDG_TELEMETRY", junk, sizeof junk);
  c.add("OTHER", junk, sizeof junk);
  EXPECT_EQ(c.channels().at("LQDG_TELEMETRY").undecodable, 1);
  EXPECT_FALSE(c.channels().at("OTHER").numbered);
  EXPECT_EQ(c.messages(), 2);
  EXPECT_EQ(c.lost(), 0);
}

}  // namespace

namespace {

TEST(RecordingUrl, AsksAUdpmUrlForALargerReceiveBufferUnlessItSaysItsOwn) {
  lqdg::host::RecordOptions o;
  o.url = "udpm://239.255.76.67:7667?ttl=0";
  EXPECT_EQ(lqdg::host::recording_url(o), "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
  o.url = "udpm://239.255.76.67:7667";
  EXPECT_EQ(lqdg::host::recording_url(o), "udpm://239.255.76.67:7667?recv_buf_size=4194304");
  o.url = "udpm://239.255.76.67:7667?recv_buf_size=1000";
  EXPECT_EQ(lqdg::host::recording_url(o), o.url);
  o.url = "memq://";
  EXPECT_EQ(lqdg::host::recording_url(o), "memq://");
  o.url = "udpm://239.255.76.67:7667?ttl=0";
  o.recv_buffer_bytes = 0;
  EXPECT_EQ(lqdg::host::recording_url(o), o.url);
}

}  // namespace
