// LCM telemetry publisher (telemetry_lcm.hpp): the queue, the drain thread, the conversions to
// the lcm-gen types of lcm/*.lcm.
#include "lqdg/host/telemetry_lcm.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <string_view>
#include <system_error>
#include <thread>
#include <variant>

#include <lcm/lcm-cpp.hpp>

#include "lqdg/base/spsc_queue.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"

namespace lqdg::host {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kIdleSleep{1};     // drain thread's poll period when idle
constexpr std::chrono::milliseconds kStatsPeriod{1000};
constexpr std::size_t kBufferBytes = 4096;             // every message here encodes in < 1 kB

template <typename Dst, typename Src, std::size_t N>
void copy_array(Dst (&dst)[N], const std::array<Src, N>& src) {
  for (std::size_t i = 0; i < N; ++i) dst[i] = static_cast<Dst>(src[i]);
}

const char* event_kind_name(lqdg::LoopEvent::Kind k) {
  switch (k) {
    case lqdg::LoopEvent::Kind::none:
      return "none";
    case lqdg::LoopEvent::Kind::transition:
      return "transition";
    case lqdg::LoopEvent::Kind::refusal:
      return "refusal";
  }
  return "unknown";
}

std::int64_t to_i64(std::uint64_t v) { return static_cast<std::int64_t>(v); }

bool parse_uint(std::string_view s, unsigned long long& out) {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size();
}

/// The flight a record belongs to, stamped by the producer (begin_flight(), publish()).
struct FlightStamp {
  std::int64_t flight_id = 0;
  std::int64_t armed_us = -1;
};
struct TelemetryItem {
  lqdg::Telemetry<double> record;
  FlightStamp flight;
};
struct TruthItem {
  SimTruth truth;
  FlightStamp flight;
};

std::int64_t wall_clock_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

struct LcmTelemetry::Impl {
  using Record = std::variant<TelemetryItem, TruthItem>;
  static_assert(std::is_trivially_copyable_v<Record>);

  // The producer's own: the flight its records are stamped with.
  FlightStamp flight{};

  // Shared between the producer and the drain thread.
  lqdg::SpscQueue<Record, kQueueCapacity> queue;
  /// The newest record's loop clock and flight, for <prefix>STATS (written by the producer).
  std::atomic<std::int64_t> last_t_us{0}, last_flight_id{0};
  std::atomic<bool> accepting{false};       ///< false before start and after stop()
  std::atomic<std::size_t> rejected{0};     ///< records refused while not accepting (producer)
  std::atomic<bool> stop_requested{false};
  std::atomic<std::uint64_t> telemetry_published{0}, truth_published{0}, events_published{0},
      stats_published{0}, publish_errors{0};
  std::atomic<const LoopTiming*> loop_timing{nullptr};  ///< set_loop_timing()

  // The drain thread's own (and the owner's before start / after join).
  std::unique_ptr<lcm::LCM> owned;
  lcm::LCM* lcm = nullptr;
  std::string ch_telemetry, ch_event, ch_truth, ch_stats;
  std::thread thread;
  bool stopped = false;  ///< stop() ran (owner's thread only)
  lqdg_lcm::telemetry_t m_telemetry{};
  lqdg_lcm::event_t m_event{};
  lqdg_lcm::sil_truth_t m_truth{};
  lqdg_lcm::stats_t m_stats{};
  std::array<std::uint8_t, kBufferBytes> buffer{};

  explicit Impl(const std::string& prefix)
      : ch_telemetry(prefix + "TELEMETRY"),
        ch_event(prefix + "EVENT"),
        ch_truth(prefix + "SIL_TRUTH"),
        ch_stats(prefix + "STATS") {
    // Room for the longest names once, so assigning them on the drain thread never allocates.
    for (std::string* s : {&m_event.kind_name, &m_event.from_name, &m_event.to_name,
                           &m_event.reason_name}) {
      s->reserve(32);
    }
  }

  [[nodiscard]] std::uint64_t dropped() const {
    return queue.dropped() + rejected.load(std::memory_order_relaxed);
  }

  /// Encodes into the preallocated buffer and publishes the bytes (the templated
  /// lcm::LCM::publish allocates a buffer per call).
  template <typename Msg>
  bool send(const std::string& channel, const Msg& msg) {
    const int size = msg.getEncodedSize();
    if (size <= 0 || static_cast<std::size_t>(size) > buffer.size()) {
      publish_errors.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    const int n = msg.encode(buffer.data(), 0, size);
    if (n != size || lcm->publish(channel, buffer.data(), static_cast<unsigned>(n)) != 0) {
      publish_errors.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }

  void send_telemetry(const TelemetryItem& item) {
    const lqdg::Telemetry<double>& t = item.record;
    lqdg_lcm::telemetry_t& m = m_telemetry;
    m.t_us = to_i64(t.t_us);
    m.step = t.step;
    m.flight_id = item.flight.flight_id;
    m.armed_us = item.flight.armed_us;
    m.state = static_cast<std::int8_t>(t.state);
    m.controller = static_cast<std::int8_t>(t.controller);
    m.health = t.health;
    m.esc_missing_mask = t.esc_missing_mask;
    m.esc_error_mask = t.esc_error_mask;
    m.saturation = t.saturation.bits;
    copy_array(m.angle, t.angle);
    copy_array(m.rate, t.rate);
    copy_array(m.setpoint, t.setpoint);
    copy_array(m.reference, t.reference);
    copy_array(m.rate_reference, t.rate_reference);
    copy_array(m.integrator, t.integrator);
    copy_array(m.torque_demand, t.torque_demand);
    copy_array(m.torque, t.torque);
    copy_array(m.torque_unallocated, t.torque_unallocated);
    copy_array(m.omega, t.omega);
    copy_array(m.esc_command, t.esc_command);
    copy_array(m.esc_rpm, t.esc_rpm);
    m.ahrs_age_s = t.ahrs_age_s;
    m.step_interval_s = t.step_interval_s;
    m.late_steps = t.late_steps;
    m.dropped_records = to_i64(dropped());
    if (send(ch_telemetry, m)) telemetry_published.fetch_add(1, std::memory_order_relaxed);

    if (t.event.kind == lqdg::LoopEvent::Kind::none) return;
    lqdg_lcm::event_t& e = m_event;
    e.t_us = to_i64(t.t_us);
    e.step = t.step;
    e.flight_id = item.flight.flight_id;
    e.kind = static_cast<std::int8_t>(t.event.kind);
    e.from_state = static_cast<std::int8_t>(t.event.from);
    e.to_state = static_cast<std::int8_t>(t.event.to);
    e.reason = static_cast<std::int8_t>(t.event.reason);
    e.kind_name = event_kind_name(t.event.kind);
    e.from_name = lqdg::to_string(t.event.from);
    e.to_name = lqdg::to_string(t.event.to);
    e.reason_name = lqdg::to_string(t.event.reason);
    if (send(ch_event, e)) events_published.fetch_add(1, std::memory_order_relaxed);
  }

  void send_truth(const TruthItem& item) {
    const SimTruth& s = item.truth;
    lqdg_lcm::sil_truth_t& m = m_truth;
    m.t_us = to_i64(s.t_us);
    m.step = to_i64(s.step);
    m.flight_id = item.flight.flight_id;
    m.armed_us = item.flight.armed_us;
    copy_array(m.angle, s.angle);
    copy_array(m.rate, s.rate);
    copy_array(m.rotor_speed, s.rotor_speed);
    copy_array(m.disturbance, s.disturbance);
    if (send(ch_truth, m)) truth_published.fetch_add(1, std::memory_order_relaxed);
  }

  void send_stats() {
    lqdg_lcm::stats_t& m = m_stats;
    m.t_us = last_t_us.load(std::memory_order_relaxed);
    m.flight_id = last_flight_id.load(std::memory_order_relaxed);
    m.wall_us = wall_clock_us();
    const std::uint64_t tel = telemetry_published.load(std::memory_order_relaxed);
    const std::uint64_t tru = truth_published.load(std::memory_order_relaxed);
    m.records_pushed = to_i64(queue.pushed());
    m.records_dropped = to_i64(dropped());
    m.records_published = to_i64(tel + tru);
    m.telemetry_published = to_i64(tel);
    m.truth_published = to_i64(tru);
    m.events_published = to_i64(events_published.load(std::memory_order_relaxed));
    m.publish_errors = to_i64(publish_errors.load(std::memory_order_relaxed));
    m.queue_high_water = static_cast<std::int32_t>(queue.high_water());
    m.queue_capacity = static_cast<std::int32_t>(kQueueCapacity);
    if (const LoopTiming* lt = loop_timing.load(std::memory_order_acquire); lt != nullptr) {
      const LatencySummary w = lt->wake.summary();
      const LatencySummary st = lt->step.summary();
      m.loop_steps = to_i64(w.count);
      m.loop_overruns = to_i64(lt->overruns.load(std::memory_order_relaxed));
      m.wake_p50_us = static_cast<float>(w.p50_us);
      m.wake_p99_us = static_cast<float>(w.p99_us);
      m.wake_p999_us = static_cast<float>(w.p999_us);
      m.wake_max_us = static_cast<float>(w.max_us);
      m.step_p50_us = static_cast<float>(st.p50_us);
      m.step_p99_us = static_cast<float>(st.p99_us);
      m.step_p999_us = static_cast<float>(st.p999_us);
      m.step_max_us = static_cast<float>(st.max_us);
    }
    if (send(ch_stats, m)) stats_published.fetch_add(1, std::memory_order_relaxed);
  }

  /// Publishes what is queued now (at most one queue's worth, so the stats stay on time).
  std::size_t drain() {
    std::size_t n = 0;
    for (; n < kQueueCapacity; ++n) {
      const Record* r = queue.front();
      if (r == nullptr) break;
      if (const auto* t = std::get_if<TelemetryItem>(r)) {
        send_telemetry(*t);
      } else if (const auto* s = std::get_if<TruthItem>(r)) {
        send_truth(*s);
      }
      queue.pop();
    }
    return n;
  }

  void run() {
    Clock::time_point next_stats = Clock::now() + kStatsPeriod;
    for (;;) {
      // Read before draining: everything pushed before stop() is then published.
      const bool stopping = stop_requested.load(std::memory_order_acquire);
      const std::size_t n = drain();
      const Clock::time_point now = Clock::now();
      if (now >= next_stats) {
        send_stats();
        next_stats += kStatsPeriod;
        if (next_stats <= now) next_stats = now + kStatsPeriod;  // after a stall: no burst
      }
      if (stopping) {
        if (n == kQueueCapacity) continue;  // more may be waiting
        break;
      }
      if (n == 0) std::this_thread::sleep_for(kIdleSleep);
    }
    send_stats();  // the final totals
  }
};

namespace {

/// Why `url_in` would not work as an LCM URL (false, `error` set), or true.
bool url_ok(const std::string& url_in, std::string& error) {
  if (url_in.size() > 2048) {  // (the messages below quote the URL)
    error = "LCM URL of " + std::to_string(url_in.size()) + " bytes; a URL is a line";
    return false;
  }
  std::string url = url_in;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env != nullptr && *env != '\0' ? env : LcmTelemetry::kDefaultUrl;
  }
  const std::string example = std::string(" (expected provider://network?options, e.g. ") +
                              LcmTelemetry::kDefaultUrl + ")";
  const std::size_t sep = url.find("://");
  if (sep == std::string::npos || sep == 0) {
    error = "LCM URL \"" + url + "\" has no provider" + example;
    return false;
  }
  const std::string provider = url.substr(0, sep);
  const std::string rest = url.substr(sep + 3);
  const std::size_t q = rest.find('?');
  const std::string network = rest.substr(0, q);
  const std::string args = q == std::string::npos ? std::string() : rest.substr(q + 1);

  if (provider == "memq" || provider == "tcpq" || provider == "mpudpm") return true;
  if (provider == "file") {
    if (network.empty()) {
      error = "LCM URL \"" + url + "\": the file provider needs a path (file:///path/log.lcmlog)";
      return false;
    }
    return true;
  }
  if (provider != "udpm") {
    error = "LCM URL \"" + url + "\": unknown provider \"" + provider +
            "\" (liblcm 1.3 has udpm, mpudpm, memq, file, tcpq)";
    return false;
  }

  // udpm://ADDRESS[:PORT][?ttl=N&recv_buf_size=N]; an empty network means LCM's default.
  if (!network.empty()) {
    const std::size_t colon = network.find(':');
    const std::string address = network.substr(0, colon);
    in_addr addr{};
    if (inet_pton(AF_INET, address.c_str(), &addr) != 1) {
      error = "LCM URL \"" + url + "\": \"" + address + "\" is not an IPv4 address" + example;
      return false;
    }
    const std::uint32_t host = ntohl(addr.s_addr);
    if ((host >> 28) != 0xEU) {
      error = "LCM URL \"" + url + "\": " + address +
              " is not a multicast address (udpm needs 224.0.0.0 to 239.255.255.255)";
      return false;
    }
    if (colon != std::string::npos) {
      unsigned long long port = 0;
      if (!parse_uint(std::string_view(network).substr(colon + 1), port) || port == 0 ||
          port > 65535) {
        error = "LCM URL \"" + url + "\": port \"" + network.substr(colon + 1) +
                "\" is not a number from 1 to 65535";
        return false;
      }
    }
  }
  std::size_t start = 0;
  while (start < args.size()) {
    const std::size_t amp = args.find('&', start);
    const std::string kv = args.substr(start, amp == std::string::npos ? amp : amp - start);
    start = amp == std::string::npos ? args.size() : amp + 1;
    if (kv.empty()) continue;
    const std::size_t eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    const std::string value = eq == std::string::npos ? std::string() : kv.substr(eq + 1);
    unsigned long long v = 0;
    if (key == "ttl") {
      if (!parse_uint(value, v) || v > 255) {
        error = "LCM URL \"" + url + "\": ttl \"" + value +
                "\" is not a number from 0 to 255 (0: packets stay on this machine)";
        return false;
      }
    } else if (key == "recv_buf_size") {
      if (!parse_uint(value, v) || v == 0 || v > 0x7fffffffULL) {
        error = "LCM URL \"" + url + "\": recv_buf_size \"" + value +
                "\" is not a positive number of bytes";
        return false;
      }
    } else if (key != "transmit_only") {
      error = "LCM URL \"" + url + "\": unknown udpm option \"" + key +
              "\" (known: ttl, recv_buf_size, transmit_only)";
      return false;
    }
  }
  return true;
}

}  // namespace

Result<void> LcmTelemetry::check_url(const std::string& url) {
  std::string why;
  if (!url_ok(url, why)) return error(std::move(why));
  return ok();
}

Result<std::unique_ptr<LcmTelemetry>> LcmTelemetry::open(const std::string& url,
                                                         const std::string& prefix) {
  std::unique_ptr<LcmTelemetry> t(new LcmTelemetry(url, prefix));
  if (!t->error_.empty()) return error(t->error_);
  return t;
}

Result<std::unique_ptr<LcmTelemetry>> LcmTelemetry::attach(lcm::LCM& lcm,
                                                           const std::string& prefix) {
  std::unique_ptr<LcmTelemetry> t(new LcmTelemetry(lcm, prefix));
  if (!t->error_.empty()) return error(t->error_);
  return t;
}

LcmTelemetry::LcmTelemetry(const std::string& url, const std::string& prefix)
    : url_(url), prefix_(prefix), impl_(std::make_unique<Impl>(prefix)) {
  (void)begin_flight();
  if (prefix_.empty()) {
    error_ = "empty LCM channel prefix";
    return;
  }
  if (!url_ok(url_, error_)) return;
  impl_->owned = std::make_unique<lcm::LCM>(url_);
  if (!impl_->owned->good()) {
    error_ = "liblcm could not open \"" + url_ +
             "\" (its own message is on stderr; for udpm, is there a route for 224.0.0.0/4?)";
    impl_->owned.reset();
    return;
  }
  impl_->lcm = impl_->owned.get();
  start();
}

LcmTelemetry::LcmTelemetry(lcm::LCM& lcm, const std::string& prefix)
    : prefix_(prefix), impl_(std::make_unique<Impl>(prefix)) {
  (void)begin_flight();
  if (prefix_.empty()) {
    error_ = "empty LCM channel prefix";
    return;
  }
  if (!lcm.good()) {
    error_ = "the LCM instance given is not open";
    return;
  }
  impl_->lcm = &lcm;
  start();
}

void LcmTelemetry::start() {
  impl_->accepting.store(true, std::memory_order_release);
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

LcmTelemetry::~LcmTelemetry() { stop(); }

void LcmTelemetry::set_loop_timing(const LoopTiming* timing) {
  if (impl_) impl_->loop_timing.store(timing, std::memory_order_release);
}

void LcmTelemetry::stop() {
  Impl& i = *impl_;
  if (i.stopped) return;
  i.stopped = true;
  i.accepting.store(false, std::memory_order_release);
  i.stop_requested.store(true, std::memory_order_release);
  if (i.thread.joinable()) i.thread.join();
}

void LcmTelemetry::publish(const lqdg::Telemetry<double>& record) {
  Impl& i = *impl_;
  // The flight's state follows every record, also one the queue then drops.
  if (record.event.kind == lqdg::LoopEvent::Kind::transition &&
      record.event.to == lqdg::LoopState::armed) {
    i.flight.armed_us = to_i64(record.t_us);
  }
  i.last_t_us.store(to_i64(record.t_us), std::memory_order_relaxed);
  i.last_flight_id.store(i.flight.flight_id, std::memory_order_relaxed);
  if (!i.accepting.load(std::memory_order_acquire)) {
    i.rejected.store(i.rejected.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return;
  }
  const FlightStamp stamp = i.flight;
  (void)i.queue.try_push_with([&record, stamp](Impl::Record& slot) noexcept {
    slot.emplace<TelemetryItem>(TelemetryItem{record, stamp});
  });
}

bool LcmTelemetry::publish_truth(const SimTruth& truth) {
  Impl& i = *impl_;
  i.last_t_us.store(to_i64(truth.t_us), std::memory_order_relaxed);
  i.last_flight_id.store(i.flight.flight_id, std::memory_order_relaxed);
  if (!i.accepting.load(std::memory_order_acquire)) {
    i.rejected.store(i.rejected.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return false;
  }
  const FlightStamp stamp = i.flight;
  return i.queue.try_push_with([&truth, stamp](Impl::Record& slot) noexcept {
    slot.emplace<TruthItem>(TruthItem{truth, stamp});
  });
}

std::int64_t LcmTelemetry::begin_flight() {
  Impl& i = *impl_;
  const std::int64_t now = wall_clock_us();
  i.flight.flight_id = std::max(now, i.flight.flight_id + 1);
  i.flight.armed_us = -1;
  return i.flight.flight_id;
}

std::int64_t LcmTelemetry::flight_id() const { return impl_->flight.flight_id; }

LcmTelemetryCounters LcmTelemetry::counters() const {
  const Impl& i = *impl_;
  LcmTelemetryCounters c;
  c.pushed = i.queue.pushed();
  c.dropped = i.dropped();
  c.telemetry_published = i.telemetry_published.load(std::memory_order_relaxed);
  c.truth_published = i.truth_published.load(std::memory_order_relaxed);
  c.published = c.telemetry_published + c.truth_published;
  c.events_published = i.events_published.load(std::memory_order_relaxed);
  c.stats_published = i.stats_published.load(std::memory_order_relaxed);
  c.publish_errors = i.publish_errors.load(std::memory_order_relaxed);
  c.high_water = i.queue.high_water();
  return c;
}

std::uint64_t LcmTelemetry::pushed() const { return impl_->queue.pushed(); }
std::uint64_t LcmTelemetry::dropped() const { return impl_->dropped(); }
std::uint64_t LcmTelemetry::published() const {
  return impl_->telemetry_published.load(std::memory_order_relaxed) +
         impl_->truth_published.load(std::memory_order_relaxed);
}

}  // namespace lqdg::host
