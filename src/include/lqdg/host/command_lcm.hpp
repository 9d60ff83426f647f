// Operator commands over LCM (lcm/command_t.lcm on <prefix>COMMAND, answers on
// <prefix>COMMAND_ACK): the firmware's command reader. A non-real-time thread receives every
// datagram, checks it (command_auth.hpp: MAC, replay, time window, bounds), hands what it
// accepts to the control loop through lock-free queues and answers each command; the loop
// only ever does non-blocking pops and pushes. docs/security.md explains why each step is there.
//
//   LCM thread:   datagram ─> rate budget ─> CommandVerifier ─> queue (64) or the disarm latch
//                   └─> refusals answered at once and published on <prefix>EVENT (both
//                       bounded per second), counted by reason
//   loop thread:  poll(cmd)   takes the disarm latch and up to 16 queued commands per step
//                 report(...) after the step: what the loop did with each (accepted, or the
//                             loop's reason) ─> queue ─> LCM thread ─> COMMAND_ACK
//   writer thread: the replay guard's state file, at most once a second, never in the way
//
// A disarm never waits behind anything: it sets a latch the next step reads, whatever the
// queue holds, and an arm or reset received before it in that step is dropped (superseded).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "lqdg/control/loop.hpp"
#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

struct CommandReaderOptions {
  std::string url;                     ///< LCM URL (lqdg-fw's --lcm-url)
  std::string prefix = "LQDG_";        ///< channels <prefix>COMMAND and <prefix>COMMAND_ACK
  VerifierSettings verifier{};         ///< keys, window, limits (its channel is set by open())
  std::string counter_file;            ///< the replay guard's state file; "" keeps it in memory
  double max_rate_hz = 200.0;          ///< commands.max_rate_hz
  double refusal_answers_per_s = 20.0;  ///< answers to unauthenticated refusals, per second
};

struct LcmCommandCounters {
  std::uint64_t received = 0;  ///< datagrams on the channel, each counted once dealt with
  std::uint64_t accepted = 0;  ///< commands the firmware obeyed (answered accepted)
  std::uint64_t refused = 0;   ///< refused, at the boundary or by the loop
  std::array<std::uint64_t, kOutcomeSlots> by_outcome{};  ///< outcome_slot() -> count
  std::array<std::uint64_t, kCommandKindCount> accepted_by_kind{};
  std::uint64_t answers_sent = 0;
  std::uint64_t answers_suppressed = 0;  ///< refusals not answered (over the answer budget)
  std::uint64_t answers_lost = 0;        ///< the loop's answer queue was full, or publish failed
  std::uint64_t refusal_events = 0;      ///< boundary refusals published on <prefix>EVENT
  std::uint64_t counter_writes = 0;      ///< state file writes
  std::uint64_t counter_write_errors = 0;
  std::string counter_error;             ///< the last write error ("" if none)
};

/// event_t.kind of a command refused at the boundary (its reason is the CommandOutcome code,
/// its reason_name the outcome's name; lcm/event_t.lcm). The loop's kinds are 1 and 2.
inline constexpr std::int8_t kCommandRefusalKind = 3;

/// The start of open()'s message when the counter file is there but cannot be used as one
/// (a bad input, not a missing resource).
inline constexpr const char* kBadCounterFile = "bad command counter file: ";

class LcmCommands {
 public:
  static constexpr const char* kDefaultPrefix = "LQDG_";
  static constexpr int kMaxPerStep = 16;  ///< queued commands one step takes at most
  /// Datagrams liblcm may hold for the reader thread (its own default, 30, drops a burst's
  /// tail). liblcm keeps each in its ring buffer at its own size, so this bounds the reader's
  /// user-space backlog: at most 512 x 64 KiB = 32 MiB if a flood sends the largest datagrams
  /// UDP carries faster than they are refused (they are refused unread: in practice the
  /// backlog stays near empty; the hostile-stream test measures it).
  static constexpr int kLcmQueueCapacity = 512;
  /// The kernel receive buffer the command socket asks for (SO_RCVBUF, LCM's recv_buf_size),
  /// capped at net.core.rmem_max: the kernel's queue, in bytes, in front of liblcm's.
  static constexpr std::size_t kRecvBufBytes = 8u << 20;

  /// Loads the counter file (missing: empty; unreadable or malformed: the reason), proves it
  /// can be written, subscribes to <prefix>COMMAND on `o.url` and starts the threads.
  [[nodiscard]] static Result<std::unique_ptr<LcmCommands>> open(CommandReaderOptions o);
  ~LcmCommands();
  LcmCommands(const LcmCommands&) = delete;
  LcmCommands& operator=(const LcmCommands&) = delete;

  /// Real-time safe (loop thread): fills this step's request and heartbeat, and applies the
  /// queued setpoints and controller switches to `cmd` (they persist in it). Returns the
  /// number of commands taken.
  int poll(OperatorCommand<double>& cmd);
  /// Real-time safe (loop thread), after the step that poll() fed: answers the commands it
  /// took with what the loop did (`event`, the state after the step).
  void report(const LoopEvent& event, LoopState state);

  [[nodiscard]] LcmCommandCounters counters() const;
  [[nodiscard]] const std::string& channel() const { return channel_; }
  [[nodiscard]] const std::string& ack_channel() const { return ack_channel_; }
  [[nodiscard]] bool insecure() const;
  [[nodiscard]] std::size_t key_count() const;
  /// The URL the reader subscribed with (with_recv_buf_size(), lcm_url.hpp): shows the receive buffer asked.
  [[nodiscard]] const std::string& subscribed_url() const;
  /// Stops the threads; the counter file is written one last time.
  void stop();

 private:
  struct Impl;
  LcmCommands();
  std::string channel_, ack_channel_;
  std::unique_ptr<Impl> impl_;
};

/// What the loop's step did with a request (`event` and the state after it).
[[nodiscard]] CommandOutcome request_outcome(Request r, const LoopEvent& event, LoopState state);

/// The counters as one JSON object: received, accepted, refused, refused_by_reason and
/// accepted_by_kind (the non-zero ones, by name), the answers and the counter file's writes.
[[nodiscard]] std::string counters_json(const LcmCommandCounters& c);

/// net.core.rmem_max (/proc/sys/net/core/rmem_max), 0 if it cannot be read.
[[nodiscard]] std::size_t kernel_rmem_max();

/// The board's wall clock (CLOCK_REALTIME), µs since the epoch.
[[nodiscard]] std::int64_t wall_clock_us();

}  // namespace lqdg::host
