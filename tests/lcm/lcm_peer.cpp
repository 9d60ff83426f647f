// lqdg-lcm-peer: the two ends of the LCM telemetry tests that need separate processes or
// another language (tests/lcm/*.sh run it).
//
//   lqdg-lcm-peer publish   --url URL --count N [--period-us P] [--prefix P]
//       N telemetry records (tests/lcm/lcm_records.hpp, one in ten with an event) and N truth
//       records through lqdg::host::LcmTelemetry, one of each every P µs (default 500); exit 0
//       if every record was published (none dropped, no publish error).
//   lqdg-lcm-peer subscribe --url URL --count N [--timeout-s T] [--ready FILE] [--prefix P]
//       receives until N telemetry and N truth messages (and their events) arrived or T s
//       (default 10) passed, checking each decoded message against the record it must carry;
//       creates FILE once subscribed. Prints the counts; exit 0 only if all N arrived intact.
//   lqdg-lcm-peer listen    --url URL [--timeout-s T] [--ready FILE] [--prefix P]
//       receives whatever a real publisher (lqdg-sil) sends until its final stats_t arrives
//       (or T s pass) and checks it against that report: every telemetry and truth message
//       published arrived, once, with consecutive steps and times, and nothing was dropped.
//   lqdg-lcm-peer sample    --out DIR
//       publishes one record of each kind through LcmTelemetry on memq://, captures the exact
//       bytes of each channel, and writes DIR/<type>.bin with, beside it, DIR/<type>.expected:
//       "fingerprint <hex>" and one "<field> <values...>" line per field of the .lcm type
//       (from the source record, not from the converter), for tests/lcm/DecodeCheck.java.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "lcm/lcm_records.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"
#include "lqdg/host/telemetry_lcm.hpp"

namespace {

using lqdg::host::LcmTelemetry;

struct Args {
  std::string mode, url = LcmTelemetry::kDefaultUrl, prefix = LcmTelemetry::kDefaultPrefix,
                    ready, out;
  std::uint32_t count = 0;
  long period_us = 500;
  double timeout_s = 10.0;
};

int usage() {
  std::cerr << "usage: lqdg-lcm-peer publish|subscribe|listen|sample [--url URL] [--prefix P] "
               "[--count N] [--period-us P] [--timeout-s T] [--ready FILE] [--out DIR]\n";
  return 2;
}

bool parse(int argc, char** argv, Args& a) {
  if (argc < 2) return false;
  a.mode = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (k == "--url") a.url = v;
    else if (k == "--prefix") a.prefix = v;
    else if (k == "--count") a.count = static_cast<std::uint32_t>(std::stoul(v));
    else if (k == "--period-us") a.period_us = std::stol(v);
    else if (k == "--timeout-s") a.timeout_s = std::stod(v);
    else if (k == "--ready") a.ready = v;
    else if (k == "--out") a.out = v;
    else return false;
  }
  return true;
}

int publish(const Args& a) {
  auto opened = LcmTelemetry::open(a.url, a.prefix);
  if (!opened) {
    std::cerr << "lqdg-lcm-peer publish: " << opened.message() << "\n";
    return 1;
  }
  std::unique_ptr<LcmTelemetry> pub = std::move(*opened);
  auto next = std::chrono::steady_clock::now();
  for (std::uint32_t i = 0; i < a.count; ++i) {
    pub->publish(lqdg_test::make_telemetry(i));
    (void)pub->publish_truth(lqdg_test::make_truth(i));
    next += std::chrono::microseconds(a.period_us);
    std::this_thread::sleep_until(next);
  }
  pub->stop();
  const lqdg::host::LcmTelemetryCounters c = pub->counters();
  std::cout << "published telemetry=" << c.telemetry_published << " truth=" << c.truth_published
            << " events=" << c.events_published << " stats=" << c.stats_published
            << " dropped=" << c.dropped << " errors=" << c.publish_errors
            << " high_water=" << c.high_water << "\n";
  const bool ok = c.telemetry_published == a.count && c.truth_published == a.count &&
                  c.dropped == 0 && c.publish_errors == 0;
  return ok ? 0 : 1;
}

struct Checker {
  std::uint32_t count = 0;
  std::map<std::int64_t, int> telemetry_seen, truth_seen, events_seen;
  std::uint64_t stats = 0, bad = 0, unexpected = 0;
  std::string first_bad;
  std::int64_t flight_id = 0;  // the first message's: the publisher flies one flight

  void note_bad(const std::string& what) {
    ++bad;
    if (first_bad.empty()) first_bad = what;
  }
  void same_flight(const char* what, std::int64_t step, std::int64_t id) {
    if (flight_id == 0) flight_id = id;
    if (id <= 0 || id != flight_id) {
      note_bad(std::string(what) + " " + std::to_string(step) + ": flight_id " +
               std::to_string(id) + ", the first message's " + std::to_string(flight_id));
    }
  }
  void on_telemetry(const lqdg_lcm::telemetry_t* m) {
    if (m->step < 0 || m->step >= count) {
      ++unexpected;
      return;
    }
    const std::string d =
        lqdg_test::diff(*m, lqdg_test::make_telemetry(static_cast<std::uint32_t>(m->step)));
    if (!d.empty()) note_bad("telemetry " + std::to_string(m->step) + ": " + d);
    same_flight("telemetry", m->step, m->flight_id);
    ++telemetry_seen[m->step];
  }
  void on_event(const lqdg_lcm::event_t* m) {
    if (m->step < 0 || m->step >= count) {
      ++unexpected;
      return;
    }
    const std::string d =
        lqdg_test::diff(*m, lqdg_test::make_telemetry(static_cast<std::uint32_t>(m->step)));
    if (!d.empty()) note_bad("event " + std::to_string(m->step) + ": " + d);
    same_flight("event", m->step, m->flight_id);
    ++events_seen[m->step];
  }
  void on_truth(const lqdg_lcm::sil_truth_t* m) {
    const std::int64_t i = m->step;
    if (i < 0 || i >= count) {
      ++unexpected;
      return;
    }
    const std::string d = lqdg_test::diff(*m, lqdg_test::make_truth(static_cast<std::uint32_t>(i)));
    if (!d.empty()) note_bad("truth " + std::to_string(i) + ": " + d);
    same_flight("truth", i, m->flight_id);
    ++truth_seen[i];
  }
  void on_stats(const lqdg_lcm::stats_t*) { ++stats; }
  // Plain functions for subscribeFunction: LCM 1.3's member-function subscribe() dispatches
  // through a pointer to member, which GCC 12 miscompiles under -fsanitize=vptr (UBSan).
  template <typename Msg, void (Checker::*Method)(const Msg*)>
  static void handler(const lcm::ReceiveBuffer*, const std::string&, const Msg* m, Checker* c) {
    (c->*Method)(m);  // Checker is not polymorphic: no vptr check here
  }
  [[nodiscard]] std::size_t expected_events() const {
    std::size_t n = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
      n += lqdg_test::make_telemetry(i).event.kind != lqdg::LoopEvent::Kind::none ? 1 : 0;
    }
    return n;
  }
  [[nodiscard]] bool complete() const {
    return telemetry_seen.size() == count && truth_seen.size() == count &&
           events_seen.size() == expected_events();
  }
};

int subscribe(const Args& a) {
  if (const auto checked = LcmTelemetry::check_url(a.url); !checked) {
    std::cerr << "lqdg-lcm-peer subscribe: " << checked.message() << "\n";
    return 1;
  }
  lcm::LCM lcm(a.url);
  if (!lcm.good()) {
    std::cerr << "lqdg-lcm-peer subscribe: liblcm could not open " << a.url << "\n";
    return 1;
  }
  Checker c;
  c.count = a.count;
  using C = Checker;
  for (lcm::Subscription* s :
       {lcm.subscribeFunction(a.prefix + "TELEMETRY",
                              &C::handler<lqdg_lcm::telemetry_t, &C::on_telemetry>, &c),
        lcm.subscribeFunction(a.prefix + "EVENT", &C::handler<lqdg_lcm::event_t, &C::on_event>,
                              &c),
        lcm.subscribeFunction(a.prefix + "SIL_TRUTH",
                              &C::handler<lqdg_lcm::sil_truth_t, &C::on_truth>, &c),
        lcm.subscribeFunction(a.prefix + "STATS", &C::handler<lqdg_lcm::stats_t, &C::on_stats>,
                              &c)}) {
    s->setQueueCapacity(100'000);
  }
  (void)lcm.getFileno();  // udpm sets up its receive socket on first use: before "ready"
  if (!a.ready.empty()) std::ofstream(a.ready) << "ready\n";

  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<long>(a.timeout_s * 1e6));
  while (!c.complete() && std::chrono::steady_clock::now() < deadline) {
    if (lcm.handleTimeout(100) < 0) break;
  }
  std::size_t dup = 0;
  for (const auto* m : {&c.telemetry_seen, &c.truth_seen, &c.events_seen}) {
    for (const auto& [k, n] : *m) dup += static_cast<std::size_t>(n - 1);
  }
  std::cout << "received telemetry=" << c.telemetry_seen.size() << "/" << a.count
            << " truth=" << c.truth_seen.size() << "/" << a.count
            << " events=" << c.events_seen.size() << "/" << c.expected_events()
            << " stats=" << c.stats << " mismatched=" << c.bad << " duplicates=" << dup
            << " unexpected=" << c.unexpected << "\n";
  if (!c.first_bad.empty()) std::cout << "first mismatch: " << c.first_bad << "\n";
  return c.complete() && c.bad == 0 && dup == 0 && c.unexpected == 0 ? 0 : 1;
}

// ---- listen: a real publisher's stream, checked against its own final report -------------

struct Listener {
  std::int64_t telemetry = 0, truth = 0, events = 0, stats = 0;
  std::int64_t first_step = -1, last_step = -1, step_gaps = 0, last_t = -1, time_back = 0;
  std::int64_t last_truth_t = -1, truth_back = 0;
  bool final_seen = false;
  lqdg_lcm::stats_t last_stats{};
  static void on_telemetry(const lcm::ReceiveBuffer*, const std::string&,
                           const lqdg_lcm::telemetry_t* m, Listener* l) {
    if (l->last_step >= 0 && m->step != l->last_step + 1) ++l->step_gaps;
    if (l->first_step < 0) l->first_step = m->step;
    if (m->t_us <= l->last_t) ++l->time_back;
    l->last_step = m->step;
    l->last_t = m->t_us;
    ++l->telemetry;
  }
  static void on_truth(const lcm::ReceiveBuffer*, const std::string&,
                       const lqdg_lcm::sil_truth_t* m, Listener* l) {
    if (m->t_us < l->last_truth_t) ++l->truth_back;
    l->last_truth_t = m->t_us;
    ++l->truth;
  }
  static void on_event(const lcm::ReceiveBuffer*, const std::string&, const lqdg_lcm::event_t*,
                       Listener* l) {
    ++l->events;
  }
  static void on_stats(const lcm::ReceiveBuffer*, const std::string&, const lqdg_lcm::stats_t* m,
                       Listener* l) {
    ++l->stats;
    l->last_stats = *m;
    // the final report (at stop()) accounts for everything pushed
    l->final_seen = m->records_pushed == m->records_published + m->records_dropped;
  }
};

int listen(const Args& a) {
  lcm::LCM lcm(a.url);
  if (!lcm.good()) {
    std::cerr << "lqdg-lcm-peer listen: liblcm could not open " << a.url << "\n";
    return 1;
  }
  Listener l;
  for (lcm::Subscription* s :
       {lcm.subscribeFunction(a.prefix + "TELEMETRY", &Listener::on_telemetry, &l),
        lcm.subscribeFunction(a.prefix + "SIL_TRUTH", &Listener::on_truth, &l),
        lcm.subscribeFunction(a.prefix + "EVENT", &Listener::on_event, &l),
        lcm.subscribeFunction(a.prefix + "STATS", &Listener::on_stats, &l)}) {
    s->setQueueCapacity(100'000);
  }
  (void)lcm.getFileno();
  if (!a.ready.empty()) std::ofstream(a.ready) << "ready\n";
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<long>(a.timeout_s * 1e6));
  // A report with everything accounted for may also be a 1 Hz one between bursts: the stream
  // is over once such a report came and then nothing for 1.5 s.
  auto last_rx = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < deadline) {
    const int r = lcm.handleTimeout(100);
    if (r < 0) break;
    const auto now = std::chrono::steady_clock::now();
    if (r > 0) last_rx = now;
    if (l.final_seen && now - last_rx > std::chrono::milliseconds(1500)) break;
  }
  const lqdg_lcm::stats_t& st = l.last_stats;
  std::cout << "received telemetry=" << l.telemetry << "/" << st.telemetry_published
            << " truth=" << l.truth << "/" << st.truth_published << " events=" << l.events << "/"
            << st.events_published << " stats=" << l.stats << " steps " << l.first_step << ".."
            << l.last_step << " gaps=" << l.step_gaps << " time_back=" << l.time_back
            << " truth_back=" << l.truth_back << " pushed=" << st.records_pushed
            << " dropped=" << st.records_dropped << " final=" << (l.final_seen ? "yes" : "no")
            << "\n";
  const bool ok = l.final_seen && l.telemetry > 0 && l.telemetry == st.telemetry_published &&
                  l.truth == st.truth_published && l.events == st.events_published &&
                  st.records_dropped == 0 && st.publish_errors == 0 && l.step_gaps == 0 &&
                  l.time_back == 0 && l.truth_back == 0;
  return ok ? 0 : 1;
}

// ---- sample: bytes for the Java decoder, with what they must decode to ----------------------

class Expected {
 public:
  explicit Expected(std::int64_t fingerprint) {
    out_ << "fingerprint " << std::hex << static_cast<std::uint64_t>(fingerprint) << std::dec
         << "\n";
    out_ << std::setprecision(17);
  }
  template <typename... V>
  void line(const char* field, const V&... v) {
    out_ << field;
    ((out_ << ' ' << +v), ...);
    out_ << '\n';
  }
  template <typename T, std::size_t N>
  void array(const char* field, const std::array<T, N>& v) {
    out_ << field;
    for (const T& x : v) out_ << ' ' << +x;
    out_ << '\n';
  }
  void text(const char* field, const std::string& s) { out_ << field << ' ' << s << '\n'; }
  [[nodiscard]] std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

bool write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(f);
}

int sample(const Args& a) {
  if (a.out.empty()) return usage();
  lcm::LCM lcm("memq://");
  std::map<std::string, std::string> captured;  // channel -> last message's bytes
  using Captured = std::map<std::string, std::string>;
  auto capture = [](const lcm::ReceiveBuffer* rbuf, const std::string& channel, Captured* into) {
    (*into)[channel] = std::string(static_cast<const char*>(rbuf->data), rbuf->data_size);
  };
  lcm.subscribeFunction("LQDG_.*", +capture, &captured)->setQueueCapacity(1000);

  std::int64_t flight_id = 0;  // the publisher's first flight
  const lqdg::Telemetry<double> t = lqdg_test::make_telemetry(13);  // with a transition
  const lqdg::host::SimTruth s = lqdg_test::make_truth(13);
  // A loop timing with known contents, so the stats' timing floats are not all zero.
  auto timing = std::make_unique<lqdg::host::LoopTiming>();
  for (std::uint64_t i = 1; i <= 1000; ++i) {
    timing->wake.record(i * 97);
    timing->step.record(3'000 + i);
  }
  timing->overruns.store(2);
  {
    auto pub_owner = LcmTelemetry::attach(lcm);
    LcmTelemetry& pub = *pub_owner.value();
    pub.set_loop_timing(timing.get());
    pub.publish(t);
    (void)pub.publish_truth(s);
    flight_id = pub.flight_id();
    pub.stop();
  }
  while (lcm.handleTimeout(200) > 0) {
  }
  for (const char* ch : {"LQDG_TELEMETRY", "LQDG_EVENT", "LQDG_SIL_TRUTH", "LQDG_STATS"}) {
    if (captured.count(ch) == 0) {
      std::cerr << "lqdg-lcm-peer sample: nothing on " << ch << "\n";
      return 1;
    }
  }

  Expected te(lqdg_lcm::telemetry_t::getHash());
  te.line("t_us", t.t_us);
  te.line("step", t.step);
  te.line("flight_id", flight_id);
  te.line("armed_us", -1);  // record 13's transition is ARMED -> FAILSAFE: never armed
  te.line("state", static_cast<int>(t.state));
  te.line("controller", static_cast<int>(t.controller));
  te.line("health", t.health);
  te.line("esc_missing_mask", t.esc_missing_mask);
  te.line("esc_error_mask", t.esc_error_mask);
  te.line("saturation", t.saturation.bits);
  te.array("angle", t.angle);
  te.array("rate", t.rate);
  te.array("setpoint", t.setpoint);
  te.array("reference", t.reference);
  te.array("rate_reference", t.rate_reference);
  te.array("integrator", t.integrator);
  te.array("torque_demand", t.torque_demand);
  te.array("torque", t.torque);
  te.array("torque_unallocated", t.torque_unallocated);
  te.array("omega", t.omega);
  te.array("esc_command", t.esc_command);
  te.array("esc_rpm", t.esc_rpm);
  te.line("ahrs_age_s", t.ahrs_age_s);
  te.line("step_interval_s", t.step_interval_s);
  te.line("late_steps", t.late_steps);
  te.line("dropped_records", 0);

  Expected ev(lqdg_lcm::event_t::getHash());
  ev.line("t_us", t.t_us);
  ev.line("step", t.step);
  ev.line("flight_id", flight_id);
  ev.line("kind", static_cast<int>(t.event.kind));
  ev.line("from_state", static_cast<int>(t.event.from));
  ev.line("to_state", static_cast<int>(t.event.to));
  ev.line("reason", static_cast<int>(t.event.reason));
  ev.text("kind_name", "transition");
  ev.text("from_name", lqdg::to_string(t.event.from));
  ev.text("to_name", lqdg::to_string(t.event.to));
  ev.text("reason_name", lqdg::to_string(t.event.reason));

  Expected tr(lqdg_lcm::sil_truth_t::getHash());
  tr.line("t_us", s.t_us);
  tr.line("step", s.step);
  tr.line("flight_id", flight_id);
  tr.line("armed_us", -1);
  tr.array("angle", s.angle);
  tr.array("rate", s.rate);
  tr.array("rotor_speed", s.rotor_speed);
  tr.array("disturbance", s.disturbance);

  // The stats' values depend on timing (its clock, the high-water mark): what C++ decodes
  // from the bytes is what Java must decode; the counts are known.
  lqdg_lcm::stats_t st;
  const std::string& sb = captured["LQDG_STATS"];
  if (st.decode(sb.data(), 0, static_cast<int>(sb.size())) < 0 || st.records_pushed != 2 ||
      st.records_published != 2 || st.events_published != 1 || st.loop_steps != 1000 ||
      st.loop_overruns != 2) {
    std::cerr << "lqdg-lcm-peer sample: the final stats are not decodable or not the totals\n";
    return 1;
  }
  if (st.t_us != static_cast<std::int64_t>(s.t_us) || st.flight_id != flight_id) {
    std::cerr << "lqdg-lcm-peer sample: the final stats are not on the last record's loop "
                 "clock and flight\n";
    return 1;
  }
  Expected sx(lqdg_lcm::stats_t::getHash());
  sx.line("t_us", st.t_us);
  sx.line("flight_id", st.flight_id);
  sx.line("wall_us", st.wall_us);
  sx.line("records_pushed", st.records_pushed);
  sx.line("records_dropped", st.records_dropped);
  sx.line("records_published", st.records_published);
  sx.line("telemetry_published", st.telemetry_published);
  sx.line("truth_published", st.truth_published);
  sx.line("events_published", st.events_published);
  sx.line("publish_errors", st.publish_errors);
  sx.line("queue_high_water", st.queue_high_water);
  sx.line("queue_capacity", st.queue_capacity);
  sx.line("loop_steps", st.loop_steps);
  sx.line("loop_overruns", st.loop_overruns);
  sx.line("wake_p50_us", st.wake_p50_us);
  sx.line("wake_p99_us", st.wake_p99_us);
  sx.line("wake_p999_us", st.wake_p999_us);
  sx.line("wake_max_us", st.wake_max_us);
  sx.line("step_p50_us", st.step_p50_us);
  sx.line("step_p99_us", st.step_p99_us);
  sx.line("step_p999_us", st.step_p999_us);
  sx.line("step_max_us", st.step_max_us);

  const std::pair<const char*, std::pair<const char*, const Expected*>> files[] = {
      {"telemetry_t", {"LQDG_TELEMETRY", &te}},
      {"event_t", {"LQDG_EVENT", &ev}},
      {"sil_truth_t", {"LQDG_SIL_TRUTH", &tr}},
      {"stats_t", {"LQDG_STATS", &sx}},
  };
  for (const auto& [type, what] : files) {
    const std::string base = a.out + "/" + type;
    if (!write_file(base + ".bin", captured[what.first]) ||
        !write_file(base + ".expected", what.second->str())) {
      std::cerr << "lqdg-lcm-peer sample: cannot write " << base << ".*\n";
      return 1;
    }
  }
  std::cout << "wrote " << a.out << "/{telemetry_t,event_t,sil_truth_t,stats_t}.{bin,expected}\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  try {
    if (!parse(argc, argv, a)) return usage();
  } catch (const std::exception&) {
    return usage();
  }
  if (a.mode == "publish") return publish(a);
  if (a.mode == "subscribe") return subscribe(a);
  if (a.mode == "sample") return sample(a);
  if (a.mode == "listen") return listen(a);
  return usage();
}
