// lqdg-lcm-logcheck: records a SIL flight's LCM stream into a standard LCM log, and checks a
// recorded log by joining the SIL's ground truth and the loop's telemetry on (flight_id, step)
// (tests/lcm/test_sil_log_join.sh runs it; docs/telemetry.md "One clock, and flights").
//
//   lqdg-lcm-logcheck record --url URL --out LOG [--ready FILE] [--timeout-s T]
//       subscribes to every channel (queue capacity 1,000,000 messages, so a busy moment
//       does not lose what the socket delivered) and writes each message to LOG
//       (lcm::LogFile: readable by lcm-logplayer and lcm-spy) until the publisher's final
//       stats_t (everything pushed accounted for) came and then nothing for 1.5 s, or T s
//       (default 60) passed. Exit 0 if that final report came.
//   lqdg-lcm-logcheck join --log LOG --out DIR --controllers NAME[,NAME...]
//       reads LOG, separates the flights by flight_id, and checks, per flight: telemetry
//       steps 0, 1, 2, ... without a gap, one controller, the controllers in the order given;
//       every sil_truth_t has the telemetry_t of its (flight_id, step), with the same t_us and
//       armed_us (the one clock), truth from that flight's release (armed_us) on, without a
//       gap; every event_t has its step's telemetry_t with the same t_us; the final stats_t
//       count as many telemetry and truth messages as the log holds. Then writes
//       DIR/<controller>.csv from the joined pairs, in the SIL CSV's columns and number format
//       (sil/outputs.cpp), so a comparison with the CSV lqdg-sil wrote shows every pair is the
//       right one. Prints what it found; exit 0 only if every check held.
// Exit 2 on bad usage.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "lqdg/control/loop.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"

namespace {

struct Args {
  std::string mode, url, out, ready, log;
  std::vector<std::string> controllers;
  double timeout_s = 60.0;
};

int usage() {
  std::cerr << "usage: lqdg-lcm-logcheck record --url URL --out LOG [--ready FILE] "
               "[--timeout-s T]\n"
               "       lqdg-lcm-logcheck join --log LOG --out DIR --controllers NAME[,NAME...]\n";
  return 2;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, ',');) v.push_back(x);
  return v;
}

bool parse(int argc, char** argv, Args& a) {
  if (argc < 2) return false;
  a.mode = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (k == "--url") a.url = v;
    else if (k == "--out") a.out = v;
    else if (k == "--ready") a.ready = v;
    else if (k == "--log") a.log = v;
    else if (k == "--controllers") a.controllers = split(v);
    else if (k == "--timeout-s") a.timeout_s = std::stod(v);
    else return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// record

struct Recorder {
  lcm::LogFile* log = nullptr;
  std::int64_t written = 0, failed = 0;
  bool final_seen = false;
};

void on_any(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Recorder* r) {
  lcm::LogEvent e{};
  e.eventnum = r->written;
  e.timestamp = rbuf->recv_utime;
  e.channel = channel;
  e.datalen = static_cast<std::int32_t>(rbuf->data_size);
  e.data = rbuf->data;
  if (r->log->writeEvent(&e) == 0) {
    ++r->written;
  } else {
    ++r->failed;
  }
  if (channel.size() >= 5 && channel.compare(channel.size() - 5, 5, "STATS") == 0) {
    lqdg_lcm::stats_t s;
    if (s.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) >= 0) {
      r->final_seen = s.records_pushed == s.records_published + s.records_dropped;
    }
  }
}

int record(const Args& a) {
  if (a.url.empty() || a.out.empty()) return usage();
  lcm::LCM lcm(a.url);
  if (!lcm.good()) {
    std::cerr << "lqdg-lcm-logcheck record: liblcm could not open " << a.url << "\n";
    return 1;
  }
  lcm::LogFile log(a.out, "w");
  if (!log.good()) {
    std::cerr << "lqdg-lcm-logcheck record: cannot write " << a.out << "\n";
    return 1;
  }
  Recorder r;
  r.log = &log;
  lcm.subscribeFunction(".*", &on_any, &r)->setQueueCapacity(1'000'000);
  if (!a.ready.empty()) std::ofstream(a.ready) << "ready\n";
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<long>(a.timeout_s * 1e6));
  auto last_rx = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < deadline) {
    const int n = lcm.handleTimeout(100);
    if (n < 0) break;
    const auto now = std::chrono::steady_clock::now();
    if (n > 0) last_rx = now;
    if (r.final_seen && now - last_rx > std::chrono::milliseconds(1500)) break;
  }
  std::cout << "recorded " << r.written << " messages into " << a.out
            << " (write errors " << r.failed << ", final stats " << (r.final_seen ? "yes" : "no")
            << ")\n";
  return r.final_seen && r.failed == 0 ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------
// join

struct FlightLog {
  std::map<std::int64_t, lqdg_lcm::telemetry_t> telemetry;  // by step
  std::vector<lqdg_lcm::sil_truth_t> truth;                  // in log order
  std::vector<lqdg_lcm::event_t> events;
  std::int64_t duplicates = 0;
};

template <typename M>
bool decode(const lcm::LogEvent& e, M& m) {
  return m.decode(e.data, 0, e.datalen) == e.datalen;
}

bool ends_with(const std::string& s, const char* tail) {
  const std::string t(tail);
  return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

const char* controller_name(std::int8_t c) {
  return lqdg::to_string(static_cast<lqdg::ControllerKind>(c));
}

void put(std::string& s, double v) {  // as sil/outputs.cpp writes a number
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  s += buf;
}

/// The SIL CSV row (sil/outputs.cpp csv_columns(), write_csv) of one joined pair.
std::string csv_row(const lqdg_lcm::telemetry_t& m, const lqdg_lcm::sil_truth_t& s) {
  std::string line;
  put(line, (static_cast<double>(s.t_us) - static_cast<double>(s.armed_us)) * 1e-6);
  auto add = [&line](const double* v, int n) {
    for (int i = 0; i < n; ++i) {
      line += ',';
      put(line, v[i]);
    }
  };
  add(s.angle, 3);
  add(s.rate, 3);
  add(m.angle, 3);
  add(m.rate, 3);
  add(m.setpoint, 3);
  add(m.reference, 3);
  add(m.integrator, 3);
  add(m.torque_demand, 3);
  add(m.torque, 3);
  add(m.omega, 4);
  add(s.rotor_speed, 4);
  add(s.disturbance, 3);
  for (int a = 0; a < 3; ++a) line += ((m.saturation >> (2 * a)) & 3) != 0 ? ",1" : ",0";
  line += ',';
  line += lqdg::to_string(static_cast<lqdg::LoopState>(m.state));
  return line;
}

const char* kCsvHeader =
    "t,roll,pitch,yaw,p,q,r,roll_meas,pitch_meas,yaw_meas,p_meas,q_meas,r_meas,"
    "roll_setpoint,pitch_setpoint,yaw_setpoint,roll_ref,pitch_ref,yaw_ref,roll_integrator,"
    "pitch_integrator,yaw_integrator,u_roll_demand,u_pitch_demand,u_yaw_demand,u_roll,u_pitch,"
    "u_yaw,omega1_cmd,omega2_cmd,omega3_cmd,omega4_cmd,omega1,omega2,omega3,omega4,d_roll,"
    "d_pitch,d_yaw,sat_roll,sat_pitch,sat_yaw,state";

int join(const Args& a) {
  if (a.log.empty() || a.out.empty() || a.controllers.empty()) return usage();
  lcm::LogFile log(a.log, "r");
  if (!log.good()) {
    std::cerr << "lqdg-lcm-logcheck join: cannot read " << a.log << "\n";
    return 1;
  }
  std::map<std::int64_t, FlightLog> flights;  // by flight_id: in the order they were flown
  lqdg_lcm::stats_t last_stats{};
  std::int64_t messages = 0, undecodable = 0, stats = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    ++messages;
    const std::string& ch = e->channel;
    if (ends_with(ch, "_TELEMETRY")) {
      lqdg_lcm::telemetry_t m;
      if (!decode(*e, m)) { ++undecodable; continue; }
      FlightLog& f = flights[m.flight_id];
      if (!f.telemetry.emplace(m.step, m).second) ++f.duplicates;
    } else if (ends_with(ch, "_SIL_TRUTH")) {
      lqdg_lcm::sil_truth_t m;
      if (!decode(*e, m)) { ++undecodable; continue; }
      flights[m.flight_id].truth.push_back(m);
    } else if (ends_with(ch, "_EVENT")) {
      lqdg_lcm::event_t m;
      if (!decode(*e, m)) { ++undecodable; continue; }
      flights[m.flight_id].events.push_back(m);
    } else if (ends_with(ch, "_STATS")) {
      if (!decode(*e, last_stats)) { ++undecodable; continue; }
      ++stats;
    }
  }

  std::vector<std::string> problems;
  auto fail = [&problems](const std::string& what) {
    if (problems.size() < 20) problems.push_back(what);
  };
  if (undecodable != 0) fail(std::to_string(undecodable) + " messages did not decode");
  if (flights.size() != a.controllers.size()) {
    fail(std::to_string(flights.size()) + " flights (flight_id) in the log, " +
         std::to_string(a.controllers.size()) + " controllers flown");
  }
  std::int64_t telemetry_total = 0, truth_total = 0, pairs_total = 0;
  std::size_t k = 0;
  for (const auto& [id, f] : flights) {
    const std::string name = k < a.controllers.size() ? a.controllers[k] : "extra";
    ++k;
    const std::string where = "flight " + std::to_string(id) + " (" + name + "): ";
    telemetry_total += static_cast<std::int64_t>(f.telemetry.size());
    truth_total += static_cast<std::int64_t>(f.truth.size());
    if (id <= 0) fail(where + "flight_id is not a wall-clock time");
    if (f.duplicates != 0) fail(where + std::to_string(f.duplicates) + " telemetry steps twice");
    if (f.telemetry.empty() || f.truth.empty()) {
      fail(where + "no telemetry or no truth");
      continue;
    }
    // Telemetry: steps 0..n-1, the loop clock rising, one controller.
    std::int64_t expect = 0, last_t = -1;
    for (const auto& [step, m] : f.telemetry) {
      if (step != expect) {
        fail(where + "telemetry step " + std::to_string(expect) + " missing");
        break;
      }
      if (m.t_us <= last_t) fail(where + "telemetry t_us not rising at step " +
                                 std::to_string(step));
      if (controller_name(m.controller) != name) {
        fail(where + "telemetry step " + std::to_string(step) + " flown by " +
             controller_name(m.controller));
        break;
      }
      last_t = m.t_us;
      ++expect;
    }
    // Truth joins its step's telemetry: same loop clock, same release.
    std::ofstream csv(a.out + "/" + name + ".csv");
    csv << kCsvHeader << '\n';
    std::int64_t prev_step = -1;
    for (const lqdg_lcm::sil_truth_t& s : f.truth) {
      const auto it = f.telemetry.find(s.step);
      const std::string at = where + "truth step " + std::to_string(s.step) + ": ";
      if (it == f.telemetry.end()) {
        fail(at + "no telemetry_t with that (flight_id, step)");
        continue;
      }
      const lqdg_lcm::telemetry_t& m = it->second;
      if (m.t_us != s.t_us) {
        fail(at + "t_us " + std::to_string(s.t_us) + ", its telemetry's " +
             std::to_string(m.t_us));
      }
      if (m.armed_us != s.armed_us || s.armed_us < 0) {
        fail(at + "armed_us " + std::to_string(s.armed_us) + ", its telemetry's " +
             std::to_string(m.armed_us));
      } else if (s.t_us < s.armed_us) {
        fail(at + "t_us " + std::to_string(s.t_us) + " before the release at " +
             std::to_string(s.armed_us));
      }
      if (prev_step >= 0 && s.step != prev_step + 1) fail(at + "truth step gap");
      if (prev_step < 0 && s.t_us != s.armed_us) fail(at + "the first truth is not the release");
      prev_step = s.step;
      csv << csv_row(m, s) << '\n';
      ++pairs_total;
    }
    for (const lqdg_lcm::event_t& e : f.events) {
      const auto it = f.telemetry.find(e.step);
      if (it == f.telemetry.end() || it->second.t_us != e.t_us) {
        fail(where + "event at step " + std::to_string(e.step) +
             " has no telemetry_t with its (flight_id, step, t_us)");
      }
    }
    std::cout << where << f.telemetry.size() << " telemetry, " << f.truth.size() << " truth, "
              << f.events.size() << " events; released at t_us " << f.truth.front().armed_us
              << "\n";
  }
  if (stats == 0) {
    fail("no stats_t in the log");
  } else if (last_stats.telemetry_published != telemetry_total ||
             last_stats.truth_published != truth_total || last_stats.records_dropped != 0) {
    fail("the final stats_t published " + std::to_string(last_stats.telemetry_published) +
         " telemetry, " + std::to_string(last_stats.truth_published) + " truth (dropped " +
         std::to_string(last_stats.records_dropped) + "); the log holds " +
         std::to_string(telemetry_total) + " and " + std::to_string(truth_total));
  }
  std::cout << messages << " messages, " << flights.size() << " flights, " << pairs_total
            << " truth/telemetry pairs\n";
  for (const std::string& p : problems) std::cout << "FAIL " << p << "\n";
  return problems.empty() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  try {
    if (!parse(argc, argv, a)) return usage();
  } catch (const std::exception&) {
    return usage();
  }
  if (a.mode == "record") return record(a);
  if (a.mode == "join") return join(a);
  return usage();
}
