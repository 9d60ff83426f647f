// The flight recorder behind `lqdg-log record` (tools/lqdg_log_record.cpp; docs/telemetry.md
// "Recording a flight"): subscribes to the LCM channels with a large receive queue, writes
// every message into a standard LCM log (lcm::LogFile: what lcm-logger writes, so
// lcm-logplayer, lcm-spy and lqdg-log read it), and counts what it did not get.
//
// Lost messages are counted two independent ways, per channel:
//   - from the sequence numbers the records carry: telemetry_t.step and sil_truth_t.step count
//     0, 1, 2, ... within a flight (flight_id), so a step missing between two received ones is
//     a lost message (the steps before the first one received are not: recording started
//     later);
//   - from the publisher's own counts: every stats_t (1 Hz) says how many telemetry, truth and
//     event messages it has published so far; between two reports of the same publisher the
//     log must hold as many as the counts rose by.
// liblcm keeps at most a subscription's queue capacity of received messages waiting for the
// handler (lcm-logger leaves it at liblcm's default of 30 messages) and drops the rest; the
// recorder raises it (--queue, default 1,000,000 messages) so a moment in which the process is
// not scheduled, or the disk is slow, loses nothing that reached the socket.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "lqdg/host/result.hpp"

namespace lqdg::host {

struct RecordOptions {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";  // the LCM URL (lqdg-sil's default)
  std::string channels = ".*";  // liblcm channel regex (POSIX extended, whole name)
  std::string out;              // the LCM log to write
  bool overwrite = false;       // replace `out` if it exists
  int queue_capacity = 1'000'000;  // messages liblcm may hold for the recorder
  // The kernel receive buffer asked for a udpm:// URL without its own recv_buf_size (bytes; 0:
  // the system's default, some 200 kB, about 0.2 s of a 500 Hz flight). The kernel grants at
  // most net.core.rmem_max.
  int recv_buffer_bytes = 4 * 1024 * 1024;
  double duration_s = 0.0;         // stop after this long (0: no limit)
  double idle_stop_s = 0.0;        // stop this long after the last message, once one came (0: never)
  double progress_s = 1.0;         // a progress line on the progress stream this often (0: none)
  std::string prefix = "LQDG_";    // the lqdg channels' prefix
};

/// What one channel brought.
struct ChannelCount {
  std::int64_t messages = 0;
  std::int64_t bytes = 0;
  bool numbered = false;          // telemetry or truth: the records carry steps
  std::int64_t flights = 0;       // flight_ids seen (numbered channels)
  std::int64_t lost_steps = 0;    // steps missing between received ones, within a flight
  std::int64_t repeated_steps = 0;  // a step not after the last one of its flight (duplicate
                                    // or out of order)
  std::int64_t first_lost_step = -1;
  std::int64_t first_lost_flight = 0;
  std::int64_t undecodable = 0;  // on an lqdg channel, but not its type (another .lcm version)
  // From the publisher's stats_t: messages it published between its first and its last report
  // in this log, and how many of them the log holds (counted = published - not_received).
  std::int64_t published_between_reports = 0;
  std::int64_t not_received = 0;  // by the publisher's counts (can be negative: duplicates)
};

/// Counts messages per channel and finds the lost ones (see the file comment). Pure: no LCM
/// connection, fed the messages in the order they arrived.
class LossCounter {
 public:
  explicit LossCounter(std::string prefix = "LQDG_");
  void add(std::string_view channel, const void* data, std::size_t size);
  [[nodiscard]] const std::map<std::string, ChannelCount, std::less<>>& channels() const {
    return channels_;
  }
  [[nodiscard]] std::int64_t messages() const { return messages_; }
  /// Lost by either count (the larger of the two per channel), over every channel.
  [[nodiscard]] std::int64_t lost() const;
  [[nodiscard]] std::int64_t stats_reports() const { return reports_; }
  [[nodiscard]] std::int64_t publisher_restarts() const { return restarts_; }

 private:
  struct Sequence {
    std::map<std::int64_t, std::int64_t> last_step;  // flight_id -> last step received
  };
  void on_stats(const void* data, std::size_t size);
  std::string prefix_;
  std::map<std::string, ChannelCount, std::less<>> channels_;
  std::map<std::string, Sequence, std::less<>> sequences_;
  std::int64_t messages_ = 0;
  // The publisher's counts at its first report, and the messages received by then.
  bool have_report_ = false;
  std::int64_t reports_ = 0, restarts_ = 0;
  std::int64_t pub0_[3] = {0, 0, 0}, rx0_[3] = {0, 0, 0}, pub_[3] = {0, 0, 0}, rx_[3] = {0, 0, 0};
  std::int64_t base_published_[3] = {0, 0, 0}, base_missing_[3] = {0, 0, 0};
};

struct RecordReport {
  LossCounter counts;
  std::int64_t written = 0;
  std::int64_t write_errors = 0;
  double seconds = 0.0;
  std::string stopped_by;  // "signal", "duration", "idle", "error", "end of log"
  std::int64_t trailing_bytes = 0;  // count_log: bytes after the last whole record (a log cut
                                    // short, or damaged there); they are not counted
};

/// The URL record() opens: `url`, with recv_buf_size=<recv_buffer_bytes> added to a udpm://
/// URL that has none.
[[nodiscard]] std::string recording_url(const RecordOptions& options);

/// Records until `stop` becomes true (a signal handler sets it), the duration or the idle time
/// passes. Errors (the URL cannot be opened, the log cannot be created) before anything was
/// recorded; after that a write error is counted and recording goes on.
[[nodiscard]] Result<RecordReport> record(const RecordOptions& options, std::ostream& progress,
                                          const std::atomic<bool>& stop);

/// Counts an existing LCM log (lcm-logger's, or one of ours) as record() would have counted it
/// live: the same report, stopped_by "end of log". Errors if it cannot be opened or holds no
/// LCM record; a log cut short (a torn last record) ends the count there, and the bytes not
/// read are in trailing_bytes.
[[nodiscard]] Result<RecordReport> count_log(const std::string& path, const std::string& prefix);

/// The report as a table, one line per channel, and a last line saying what was lost.
[[nodiscard]] std::string format_report(const RecordReport& report, const std::string& out);

}  // namespace lqdg::host
