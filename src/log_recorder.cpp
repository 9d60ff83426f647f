#include "lqdg/host/log_recorder.hpp"

#include <lcm/lcm-cpp.hpp>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ostream>
#include <sstream>

#include "lqdg/host/lcm_url.hpp"
#include "lqdg_lcm/sil_truth_t.hpp"
#include "lqdg_lcm/stats_t.hpp"
#include "lqdg_lcm/telemetry_t.hpp"

namespace lqdg::host {

LossCounter::LossCounter(std::string prefix) : prefix_(std::move(prefix)) {}

void LossCounter::add(std::string_view channel, const void* data, std::size_t size) {
  ++messages_;
  auto it = channels_.find(channel);
  if (it == channels_.end()) it = channels_.emplace(std::string(channel), ChannelCount{}).first;
  ChannelCount& c = it->second;
  ++c.messages;
  c.bytes += static_cast<std::int64_t>(size);
  if (channel.substr(0, std::min(channel.size(), prefix_.size())) != prefix_) return;
  const std::string_view name = channel.substr(prefix_.size());
  const int n = static_cast<int>(std::min<std::size_t>(size, 1u << 30));
  std::int64_t flight = 0, step = 0;
  if (name == "TELEMETRY") {
    lqdg_lcm::telemetry_t m;
    if (m.decode(data, 0, n) < 0) {
      ++c.undecodable;
      return;
    }
    flight = m.flight_id;
    step = m.step;
  } else if (name == "SIL_TRUTH") {
    lqdg_lcm::sil_truth_t m;
    if (m.decode(data, 0, n) < 0) {
      ++c.undecodable;
      return;
    }
    flight = m.flight_id;
    step = m.step;
  } else {
    if (name == "STATS") on_stats(data, size);
    return;
  }
  c.numbered = true;
  auto& last = sequences_[std::string(channel)].last_step;
  const auto f = last.find(flight);
  if (f == last.end()) {
    last.emplace(flight, step);
    ++c.flights;
    return;
  }
  if (step <= f->second) {
    ++c.repeated_steps;
    return;
  }
  if (step > f->second + 1) {
    if (c.first_lost_step < 0) {
      c.first_lost_step = f->second + 1;
      c.first_lost_flight = flight;
    }
    c.lost_steps += step - f->second - 1;
  }
  f->second = step;
}

void LossCounter::on_stats(const void* data, std::size_t size) {
  lqdg_lcm::stats_t s;
  if (s.decode(data, 0, static_cast<int>(std::min<std::size_t>(size, 1u << 30))) < 0) {
    ++channels_[prefix_ + "STATS"].undecodable;
    return;
  }
  ++reports_;
  const std::int64_t pub[3] = {s.telemetry_published, s.truth_published, s.events_published};
  const char* names[3] = {"TELEMETRY", "SIL_TRUTH", "EVENT"};
  std::int64_t rx[3];
  for (int i = 0; i < 3; ++i) {
    const auto it = channels_.find(prefix_ + names[i]);
    rx[i] = it == channels_.end() ? 0 : it->second.messages;
  }
  const bool restarted = have_report_ && (pub[0] < pub_[0] || pub[1] < pub_[1] || pub[2] < pub_[2]);
  if (restarted) {  // a new publisher (or the same restarted): close the last one's account
    ++restarts_;
    for (int i = 0; i < 3; ++i) {
      base_published_[i] += pub_[i] - pub0_[i];
      base_missing_[i] += (pub_[i] - pub0_[i]) - (rx_[i] - rx0_[i]);
    }
  }
  if (!have_report_ || restarted) {
    for (int i = 0; i < 3; ++i) {
      pub0_[i] = pub[i];
      rx0_[i] = rx[i];
    }
    have_report_ = true;
  }
  for (int i = 0; i < 3; ++i) {
    pub_[i] = pub[i];
    rx_[i] = rx[i];
    ChannelCount& c = channels_[prefix_ + names[i]];
    c.published_between_reports = base_published_[i] + (pub_[i] - pub0_[i]);
    c.not_received = base_missing_[i] + (pub_[i] - pub0_[i]) - (rx_[i] - rx0_[i]);
  }
}

std::int64_t LossCounter::lost() const {
  std::int64_t n = 0;
  for (const auto& [name, c] : channels_) n += std::max(c.lost_steps, c.not_received);
  return n;
}

namespace {

struct Sink {
  lcm::LogFile* log;
  RecordReport* report;
};

void on_message(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Sink* s) {
  lcm::LogEvent e{};
  e.eventnum = s->report->written;
  e.timestamp = rbuf->recv_utime;
  e.channel = channel;
  e.datalen = static_cast<std::int32_t>(rbuf->data_size);
  e.data = rbuf->data;
  if (s->log->writeEvent(&e) == 0) {
    ++s->report->written;
  } else {
    ++s->report->write_errors;
  }
  s->report->counts.add(channel, rbuf->data, rbuf->data_size);
}

}  // namespace

std::string recording_url(const RecordOptions& o) {
  return with_recv_buf_size(o.url, o.recv_buffer_bytes > 0 ? static_cast<std::size_t>(o.recv_buffer_bytes) : 0);
}

Result<RecordReport> record(const RecordOptions& o, std::ostream& progress,
                            const std::atomic<bool>& stop) {
  if (o.out.empty()) return error("no output log given");
  struct stat st {};
  if (::stat(o.out.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) return error(o.out + " exists and is not a regular file");
    if (!o.overwrite) return error(o.out + " exists (--force replaces it)");
  }
  const std::string url = recording_url(o);
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    return error("liblcm cannot open " + url +
                 " (a machine without a default route needs the multicast route: "
                 "ip route add 224.0.0.0/4 dev lo)");
  }
  lcm::LogFile log(o.out, "w");
  if (!log.good()) return error("cannot create " + o.out);
  RecordReport report{LossCounter(o.prefix), 0, 0, 0.0, ""};
  Sink sink{&log, &report};
  lcm::Subscription* sub = lcm.subscribeFunction(o.channels, &on_message, &sink);
  if (sub == nullptr) return error("liblcm refused the channel pattern " + o.channels);
  sub->setQueueCapacity(o.queue_capacity);
  progress << "lqdg-log record: recording " << url << " channels " << o.channels << " into "
           << o.out << " (queue " << o.queue_capacity << " messages)" << std::endl;

  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_rx = start, next_progress = start;
  const auto seconds = [](double s) {
    return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(s));
  };
  std::int64_t last_messages = 0;
  for (;;) {
    if (stop.load()) {
      report.stopped_by = "signal";
      break;
    }
    const int n = lcm.handleTimeout(50);
    const auto now = clock::now();
    if (n < 0 && (stop.load() || errno == EINTR)) continue;  // a signal broke the wait
    if (n < 0) {
      report.stopped_by = "error";
      progress << "lqdg-log record: liblcm failed while receiving; stopping" << std::endl;
      break;
    }
    if (n > 0) last_rx = now;
    if (o.duration_s > 0 && now - start >= seconds(o.duration_s)) {
      report.stopped_by = "duration";
      break;
    }
    if (o.idle_stop_s > 0 && report.counts.messages() > 0 && now - last_rx >= seconds(o.idle_stop_s)) {
      report.stopped_by = "idle";
      break;
    }
    if (o.progress_s > 0 && now >= next_progress) {
      const double t = std::chrono::duration<double>(now - start).count();
      const std::int64_t m = report.counts.messages();
      char line[200];
      std::snprintf(line, sizeof line, "lqdg-log record: %.0f s, %lld messages (%.0f/s), %lld lost",
                    t, static_cast<long long>(m),
                    static_cast<double>(m - last_messages) / std::max(o.progress_s, 1e-3),
                    static_cast<long long>(report.counts.lost()));
      progress << line << std::endl;
      last_messages = m;
      next_progress = now + seconds(o.progress_s);
    }
  }
  // What liblcm still holds for us: handle it without waiting.
  while (lcm.handleTimeout(0) > 0) {
  }
  report.seconds = std::chrono::duration<double>(clock::now() - start).count();
  return report;
}

Result<RecordReport> count_log(const std::string& path, const std::string& prefix) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return error(path + ": no such file");
  if (!S_ISREG(st.st_mode)) return error(path + " is not a regular file (an LCM log is one)");
  lcm::LogFile log(path, "r");
  if (!log.good()) return error("cannot read " + path + " as an LCM log");
  RecordReport report{LossCounter(prefix), 0, 0, 0.0, "end of log"};
  // Records back to back: a 28-byte header (sync word, event number, timestamp, channel and
  // data lengths), the channel, the data. What the file holds besides is a torn last record
  // (a log cut short) or damage the reader skipped.
  std::int64_t first = -1, last = -1, whole = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    whole += 28 + static_cast<std::int64_t>(e->channel.size()) + std::max(0, e->datalen);
    if (first < 0) first = e->timestamp;
    last = e->timestamp;
    ++report.written;
    report.counts.add(e->channel, e->data, static_cast<std::size_t>(std::max(0, e->datalen)));
  }
  if (report.written == 0) return error(path + " holds no LCM record (not an LCM log?)");
  report.trailing_bytes = std::max<std::int64_t>(0, static_cast<std::int64_t>(st.st_size) - whole);
  report.seconds = first < 0 ? 0.0 : static_cast<double>(last - first) * 1e-6;
  return report;
}

std::string format_report(const RecordReport& r, const std::string& out) {
  std::ostringstream s;
  char line[400];
  std::snprintf(line, sizeof line, "%s: %lld messages in %.1f s (stopped by %s), %lld write errors\n",
                out.c_str(), static_cast<long long>(r.written), r.seconds, r.stopped_by.c_str(),
                static_cast<long long>(r.write_errors));
  s << line;
  std::snprintf(line, sizeof line, "  %-22s %9s %11s %8s %10s %9s %14s\n", "channel", "messages",
                "bytes", "flights", "lost(seq)", "repeated", "lost(stats_t)");
  s << line;
  for (const auto& [name, c] : r.counts.channels()) {
    char seq[32] = "-", rep[32] = "-", fl[32] = "-", pub[48] = "-";
    if (c.numbered) {
      std::snprintf(seq, sizeof seq, "%lld", static_cast<long long>(c.lost_steps));
      std::snprintf(rep, sizeof rep, "%lld", static_cast<long long>(c.repeated_steps));
      std::snprintf(fl, sizeof fl, "%lld", static_cast<long long>(c.flights));
    }
    if (c.published_between_reports > 0 || c.not_received != 0) {
      std::snprintf(pub, sizeof pub, "%lld of %lld", static_cast<long long>(c.not_received),
                    static_cast<long long>(c.published_between_reports));
    }
    std::snprintf(line, sizeof line, "  %-22s %9lld %11lld %8s %10s %9s %14s\n", name.c_str(),
                  static_cast<long long>(c.messages), static_cast<long long>(c.bytes), fl, seq,
                  rep, pub);
    s << line;
    if (c.first_lost_step >= 0) {
      std::snprintf(line, sizeof line, "    first lost: step %lld of flight %lld\n",
                    static_cast<long long>(c.first_lost_step),
                    static_cast<long long>(c.first_lost_flight));
      s << line;
    }
    if (c.undecodable > 0) {
      std::snprintf(line, sizeof line, "    %lld messages not of this lqdg version's type\n",
                    static_cast<long long>(c.undecodable));
      s << line;
    }
  }
  if (r.counts.stats_reports() == 0) {
    s << "  no stats_t received: losses counted from the step numbers only\n";
  } else if (r.counts.publisher_restarts() > 0) {
    std::snprintf(line, sizeof line, "  %lld publisher restarts (counts went back)\n",
                  static_cast<long long>(r.counts.publisher_restarts()));
    s << line;
  }
  if (r.trailing_bytes > 0) {
    std::snprintf(line, sizeof line,
                  "  the last %lld bytes are not a whole LCM record (the log was cut short or "
                  "is damaged there): not counted\n",
                  static_cast<long long>(r.trailing_bytes));
    s << line;
  }
  std::snprintf(line, sizeof line, "lost: %lld messages\n", static_cast<long long>(r.counts.lost()));
  s << line;
  return s.str();
}

}  // namespace lqdg::host
