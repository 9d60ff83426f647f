// The operator's side of the command link (lqdg-cmd; docs/security.md): the key, the sender's
// counter (a small state file per user and key, locked while a counter is drawn, so a
// `lqdg-cmd hold` and a `lqdg-cmd arm` in another terminal never reuse one), signing and
// sending commands on <prefix>COMMAND, and matching the firmware's answers on
// <prefix>COMMAND_ACK to them. An "accepted" counts only if the answer's MAC is right; an
// unauthenticated refusal is reported as such (anyone on the LAN could have sent it).
//
// The programs' loops live here too: request() (send, resend until answered: the same bytes,
// or for a disarm a new disarm),
// run_hold() (`lqdg-cmd hold`: heartbeats, Ctrl-C disarms) and run_console() (`lqdg-cmd
// console`: keys for arm/disarm/reset/setpoints, a live status line).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>
#include <vector>

#include "lqdg/control/loop.hpp"
#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/excitation.hpp"
#include "lqdg/host/result.hpp"

namespace lcm {
class LCM;
class ReceiveBuffer;
}  // namespace lcm

namespace lqdg::host {

struct OperatorOptions {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string prefix = "LQDG_";
  std::string key_file;      ///< "": default_operator_key_path()
  std::uint32_t key_id = 0;  ///< 0: the key file's first key
  bool insecure = false;     ///< no key, no MAC (for lqdg-fw --insecure-commands)
  std::uint32_t sender = 0;  ///< 0: this user's sender id (the state file's)
  std::string state_dir;     ///< "": $XDG_STATE_HOME/lqdg, else $HOME/.local/state/lqdg
  bool telemetry = false;    ///< also listen to <prefix>TELEMETRY (the console's status line)
};

/// The per-user sender state: `<dir>/sender-<key id>` holds the sender id and the last counter.
class SenderState {
 public:
  /// Opens (creating the directory 0700 and the file 0600 if needed) the state of `key_id`;
  /// `sender` 0 takes the file's id, or draws a random one on first use.
  [[nodiscard]] static Result<SenderState> open(const std::string& dir, std::uint32_t key_id,
                                                std::uint32_t sender);
  /// The next counter: max(now in µs since the epoch, last + 1), recorded under an exclusive
  /// lock of the file before it is returned.
  [[nodiscard]] Result<std::uint64_t> next_counter();
  /// The same on a descriptor of the file that the caller holds locked (flock LOCK_EX).
  [[nodiscard]] Result<std::uint64_t> next_counter_locked(int fd);
  [[nodiscard]] std::uint32_t sender() const { return sender_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::uint32_t sender_ = 0;
  bool fixed_sender_ = false;
};

/// The default state directory ("" if neither XDG_STATE_HOME nor HOME is set).
[[nodiscard]] std::string default_state_dir();

/// The firmware's answer to one command, as lqdg-cmd sees it.
struct Answer {
  bool received = false;       ///< an answer arrived
  bool authenticated = false;  ///< its MAC is right under our key (never in insecure mode)
  bool accepted = false;
  CommandOutcome outcome = CommandOutcome::applied;
  std::string name, detail;
  LoopState state = LoopState::disarmed;
  double rtt_s = 0.0;          ///< from the first send to the answer
  bool copy_seen = false;      ///< the firmware answered a resent copy as a replay
};

/// The latest telemetry, for the console.
struct TelemetryView {
  bool have = false;
  LoopState state = LoopState::disarmed;
  ControllerKind controller = ControllerKind::lqdg;
  std::array<double, 3> angle{}, setpoint{};
};

class OperatorLink {
 public:
  [[nodiscard]] static Result<std::unique_ptr<OperatorLink>> open(const OperatorOptions& o);
  ~OperatorLink();
  OperatorLink(const OperatorLink&) = delete;
  OperatorLink& operator=(const OperatorLink&) = delete;

  /// Fills in key id, sender, counter and time, signs, sends once. Returns the counter.
  [[nodiscard]] Result<std::uint64_t> send(CommandFields body);
  /// Sends `body` and waits up to `timeout_s` for its answer, resending every `resend_s` (0:
  /// never): the same bytes, except a disarm, which is resent as a new disarm (new counter,
  /// signed again; disarms are idempotent, and a copy of one whose answer a flood lost could
  /// only be answered `replay`). The answer to any of them is the answer. A final answer:
  /// authenticated (or insecure) and not a replay of a copy; an unauthenticated refusal is
  /// returned only when nothing better came in time.
  [[nodiscard]] Result<Answer> request(CommandFields body, double timeout_s, double resend_s);
  /// Handles incoming messages for up to `timeout_ms`.
  void pump(int timeout_ms);
  /// Answers to commands sent with send(), as they arrive (final ones only, see request()).
  std::function<void(std::uint64_t counter, const Answer&)> on_answer;

  [[nodiscard]] const TelemetryView& telemetry() const { return telemetry_; }
  [[nodiscard]] std::uint32_t key_id() const { return key_.id; }
  [[nodiscard]] std::uint32_t sender() const { return state_.sender(); }
  [[nodiscard]] bool insecure() const { return o_.insecure; }
  [[nodiscard]] const std::string& key_path() const { return key_path_; }
  [[nodiscard]] std::uint64_t unauthenticated_accepts() const { return bad_accepts_; }

 private:
  OperatorLink() = default;
  void on_ack(const lcm::ReceiveBuffer* rbuf);
  void on_telemetry(const lcm::ReceiveBuffer* rbuf);
  struct Pending {
    std::int64_t sent_us = 0;
    Answer unauth;  ///< an unauthenticated refusal, kept until something better comes
    bool copy_seen = false;
  };

  OperatorOptions o_;
  std::string key_path_;
  CommandKey key_{};
  SenderState state_;
  std::unique_ptr<lcm::LCM> lcm_;
  std::string channel_, ack_channel_;
  std::map<std::uint64_t, Pending> pending_;
  std::map<std::uint64_t, Answer> finished_;  ///< for request(); bounded
  std::vector<std::uint8_t> last_bytes_;       ///< the datagram send() published last
  TelemetryView telemetry_{};
  std::uint64_t bad_accepts_ = 0;
};

/// Exit statuses of lqdg-cmd (its --help and docs/security.md).
inline constexpr int kExitAccepted = 0;
inline constexpr int kExitRefused = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitNoAnswer = 3;

/// One line for the operator: "accepted: arm_command (ARMING)", "refused: replay: <detail>".
[[nodiscard]] std::string answer_text(const Answer& a);
/// The exit status for an answer (0 accepted, 1 refused, 3 none).
[[nodiscard]] int answer_exit(const Answer& a);

struct HoldOptions {
  double rate_hz = 10.0;        ///< heartbeats per second (with `excite`: setpoints per second)
  bool arm = false;             ///< arm once the first heartbeats are answered
  double duration_s = 0.0;      ///< 0: until stopped
  double timeout_s = 1.0;       ///< for the arm and the final disarm's answers
  double status_period_s = 1.0; ///< status line on `out` (0: none)
  /// Identification excitation (docs/identification.md), checked by the caller: from the
  /// first answer that reports ARMED, every heartbeat is a setpoint command carrying the
  /// excitation of each axis named here (0 on the others: the rig is held level), timed from
  /// that answer; once every excitation has ended, a level setpoint and plain heartbeats again.
  /// Leaving ARMED stops it.
  std::vector<Excitation> excite;
  std::uint64_t excite_seed = 1;  ///< the PRBS bits' seed
};
/// `lqdg-cmd hold`: heartbeats at `rate_hz` until `stop` (SIGINT/SIGTERM) or the duration,
/// then a disarm. Returns the exit status: that of the disarm's answer.
int run_hold(OperatorLink& link, const HoldOptions& o, const std::atomic<bool>& stop,
             std::FILE* out);

struct ConsoleOptions {
  double rate_hz = 10.0;  ///< heartbeats per second
  double step_deg = 1.0;  ///< setpoint change per key press (roll, pitch); yaw 5x
  double timeout_s = 1.0;
};
/// `lqdg-cmd console`: reads keys from `in_fd` (raw mode if it is a terminal), heartbeats,
/// a status line on `out`. Quit (q, Ctrl-C, Ctrl-D, end of input) disarms first.
int run_console(OperatorLink& link, const ConsoleOptions& o, const std::atomic<bool>& stop,
                int in_fd, std::FILE* out);

/// The console's key map, for --help and docs.
[[nodiscard]] const char* console_keys_help();

}  // namespace lqdg::host
