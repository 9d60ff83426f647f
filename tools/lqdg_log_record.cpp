// lqdg-log-record (`lqdg-log record` runs it): records lqdg's LCM channels into a standard LCM
// log without losing what reached the socket, and reports what was lost anyway, per channel,
// from the records' step numbers and the publisher's counts (src/log_recorder.cpp does the work;
// docs/telemetry.md "Recording a flight").
//
//   lqdg-log-record run.lcmlog                       until Ctrl-C
//   lqdg-log-record run.lcmlog --idle-stop 2         until 2 s after the last message
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "lqdg/host/cli.hpp"
#include "lqdg/host/log_recorder.hpp"
#include "lqdg/host/rt.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/toml_reader.hpp"

namespace {

namespace cli = lqdg::host::cli;
using lqdg::host::Need;

constexpr int kExitComplete = 0;
constexpr int kExitLost = 1;
constexpr int kExitCannotRecord = 3;

constexpr const char* kFooter =
    "Exit status: 0 recorded (--count: counted), nothing lost; 1 recorded, but messages were lost (by\n"
    "the step numbers or the publisher's counts) or could not be written (--count: or the log\n"
    "ends in a damaged record): the report says which; 2 a bad\n"
    "option or config file; 3 cannot record (the LCM URL cannot be opened, the log cannot be\n"
    "created or exists without --force; --count: the log cannot be read).\n"
    "Stops on Ctrl-C (SIGINT) or SIGTERM, after --duration, or --idle-stop seconds after the\n"
    "last message. The log is a standard LCM log: lcm-logplayer, lcm-spy\n"
    "(--lcm-url 'file://LOG?speed=1') and lqdg-log summary|csv|mcap read it.\n"
    "A machine without a default route needs the multicast route first:\n"
    "  sudo ip route add 224.0.0.0/4 dev lo";

constexpr std::size_t kMaxConfigBytes = 64 * 1024;

/// The [record] table of a config file into `o`; flags given on the command line win later.
lqdg::host::Result<void> read_config(const std::string& path, lqdg::host::RecordOptions& o) {
  auto text = lqdg::host::read_text_file(path, "config file", kMaxConfigBytes);
  if (!text) return text.error();
  auto doc = lqdg::host::TomlDocument::parse(*text, path);
  if (!doc) return doc.error();
  lqdg::host::TomlTable root = doc->root();
  lqdg::host::TomlTable t = root.table("record", Need::required);
  if (root.only({"record"}) &&
      t.only({"url", "channels", "queue", "recv_buffer", "duration_s", "idle_stop_s", "progress_s", "prefix"}) &&
      t.string("url", o.url, Need::optional, "an LCM URL") &&
      t.string("channels", o.channels, Need::optional, "a channel regex") &&
      t.integer("queue", o.queue_capacity, Need::optional, "messages") &&
      t.integer("recv_buffer", o.recv_buffer_bytes, Need::optional, "bytes") &&
      t.number("duration_s", o.duration_s, Need::optional, "s") &&
      t.number("idle_stop_s", o.idle_stop_s, Need::optional, "s") &&
      t.number("progress_s", o.progress_s, Need::optional, "s") &&
      t.string("prefix", o.prefix, Need::optional, "a channel prefix")) {
    if (o.queue_capacity < 100 || o.queue_capacity > 100'000'000) {
      t.fail("queue", "must be in [100, 100000000] messages");
    } else if (o.recv_buffer_bytes < 0 || o.recv_buffer_bytes > (1 << 30)) {
      t.fail("recv_buffer", "must be in [0, 1073741824] bytes");
    } else if (!(o.duration_s >= 0 && o.duration_s <= 7 * 86400.0)) {
      t.fail("duration_s", "in [0, 604800] s");
    } else if (!(o.idle_stop_s >= 0 && o.idle_stop_s <= 86400.0)) {
      t.fail("idle_stop_s", "in [0, 86400] s");
    } else if (!(o.progress_s >= 0 && o.progress_s <= 3600.0)) {
      t.fail("progress_s", "in [0, 3600] s");
    } else if (o.url.empty() || o.channels.empty()) {
      t.fail(o.url.empty() ? "url" : "channels", "must not be empty");
    }
  }
  if (doc->failed()) return doc->error();
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "lqdg-log record: records LCM channels into a standard LCM log with a large receive queue, "
      "and reports the messages lost, per channel (from telemetry_t/sil_truth_t step numbers and "
      "the publisher's stats_t counts).",
      "lqdg-log-record"};
  app.footer(kFooter);
  lqdg::host::RecordOptions o;
  std::string config;
  bool quiet = false;
  auto* log_arg = app.add_option("log", o.out, "the LCM log to write");
  app.add_option("--config", config,
                 "a TOML file with a [record] table: url, channels, queue, recv_buffer, duration_s, "
                 "idle_stop_s, progress_s, prefix (flags given here win)");
  auto* url = app.add_option("--url", o.url, "the LCM URL to record")->capture_default_str();
  auto* channels = app.add_option("--channels", o.channels,
                                  "the channels to record: a POSIX regex matched against the "
                                  "whole name")->capture_default_str();
  auto* queue = app.add_option("--queue", o.queue_capacity,
                               "messages liblcm may hold for the recorder (lcm-logger: 30)")
                    ->check(cli::integer(100, 100'000'000, "messages"))->capture_default_str();
  auto* recv = app.add_option("--recv-buffer", o.recv_buffer_bytes,
                              "kernel receive buffer asked for a udpm:// URL without its own "
                              "recv_buf_size (0: the system default; the kernel grants at most "
                              "net.core.rmem_max)")
                   ->check(cli::integer(0, 1 << 30, "bytes"))->capture_default_str();
  auto* duration = app.add_option("--duration", o.duration_s, "stop after this long (0: no limit)")
                       ->check(cli::number(0, 7 * 86400.0, "s"))->capture_default_str();
  auto* idle = app.add_option("--idle-stop", o.idle_stop_s,
                              "stop this long after the last message, once one came (0: never)")
                   ->check(cli::number(0, 86400.0, "s"))->capture_default_str();
  auto* progress = app.add_option("--progress", o.progress_s,
                                  "a progress line on stderr this often (0: none)")
                       ->check(cli::number(0, 3600.0, "s"))->capture_default_str();
  auto* prefix = app.add_option("--prefix", o.prefix, "the lqdg channels' prefix")
                     ->capture_default_str();
  app.add_flag("-f,--force", o.overwrite, "replace the log if it exists");
  std::string count;
  app.add_option("--count", count,
                 "record nothing: count the log LOG (e.g. lcm-logger's) as a recording would have, "
                 "and report its losses the same way (then the positional log is not needed)");
  app.add_flag("-q,--quiet", quiet, "no progress lines and no report unless something was lost");
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;
  if (!count.empty()) {
    if (log_arg->count() > 0) {
      std::cerr << "lqdg-log record: --count reads a log and records nothing: give no log to write\n";
      return cli::kExitUsage;
    }
    auto report = lqdg::host::count_log(count, o.prefix);
    if (!report) {
      std::cerr << "lqdg-log record: " << report.message() << "\n";
      return kExitCannotRecord;
    }
    std::cout << lqdg::host::format_report(*report, count) << std::flush;
    return report->counts.lost() > 0 || report->trailing_bytes > 0 ? kExitLost : kExitComplete;
  }
  if (log_arg->count() == 0) {
    std::cerr << "lqdg-log record: the log to write is required (or --count LOG)\n";
    return cli::kExitUsage;
  }

  if (!config.empty()) {
    lqdg::host::RecordOptions from_file;
    from_file.out = o.out;
    from_file.overwrite = o.overwrite;
    if (auto r = read_config(config, from_file); !r) {
      std::cerr << "lqdg-log record: " << r.message() << "\n";
      return cli::kExitUsage;
    }
    // The flags given on the command line win over the file.
    if (url->count() > 0) from_file.url = o.url;
    if (channels->count() > 0) from_file.channels = o.channels;
    if (queue->count() > 0) from_file.queue_capacity = o.queue_capacity;
    if (recv->count() > 0) from_file.recv_buffer_bytes = o.recv_buffer_bytes;
    if (duration->count() > 0) from_file.duration_s = o.duration_s;
    if (idle->count() > 0) from_file.idle_stop_s = o.idle_stop_s;
    if (progress->count() > 0) from_file.progress_s = o.progress_s;
    if (prefix->count() > 0) from_file.prefix = o.prefix;
    o = from_file;
  }
  if (quiet) o.progress_s = 0;

  const std::atomic<bool>& stop = lqdg::host::stop_on_signals();
  auto report = lqdg::host::record(o, std::cerr, stop);
  if (!report) {
    std::cerr << "lqdg-log record: " << report.message() << "\n";
    return kExitCannotRecord;
  }
  const bool lost = report->counts.lost() > 0 || report->write_errors > 0;
  if (!quiet || lost) std::cout << lqdg::host::format_report(*report, o.out) << std::flush;
  return lost ? kExitLost : kExitComplete;
}
