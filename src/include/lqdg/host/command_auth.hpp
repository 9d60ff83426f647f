// Authentication of operator commands (lcm/command_t.lcm, docs/security.md): the keys and
// their files, the MAC over a command's canonical bytes and over the firmware's answer, the
// replay guard (the last counter accepted per key and sender, kept in a state file across
// restarts), and the verifier that turns one received datagram into an accepted command or a
// refusal with its reason. Cryptography is libsodium's crypto_auth (HMAC-SHA-512-256, 32-byte
// keys and tags, constant-time verification); nothing here is hand-made cryptography.
//
// The verifier (CommandVerifier::check) is pure: bytes and the board's clock in, a verdict
// out, no thread, no I/O. The firmware's LCM thread (command_lcm.hpp) calls it for every
// datagram; the unit tests and the fuzz target call it directly.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lqdg/control/inputs.hpp"
#include "lqdg/control/loop.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

inline constexpr std::size_t kCommandKeyBytes = 32;  ///< crypto_auth_KEYBYTES
inline constexpr std::size_t kCommandMacBytes = 32;  ///< crypto_auth_BYTES
/// A command_t is 93 bytes on the wire (61 without a MAC); anything larger than this is refused
/// unread.
inline constexpr std::size_t kMaxCommandBytes = 128;
/// A key file holds at most this many keys (one per line; more than two only while rotating).
inline constexpr std::size_t kMaxKeys = 16;
inline constexpr std::size_t kMaxKeyFileBytes = 16 * 1024;

/// Initializes libsodium once (thread-safe); the reason if it cannot (no entropy source).
[[nodiscard]] Result<void> crypto_init();

// ---- keys ----------------------------------------------------------------------------------

struct CommandKey {
  std::uint32_t id = 0;  ///< 1 .. 2^31 - 1 (an LCM int32 that is never negative)
  std::array<std::uint8_t, kCommandKeyBytes> secret{};
};

/// A fresh key from libsodium's CSPRNG; `id` 0 draws a random id too.
[[nodiscard]] CommandKey generate_key(std::uint32_t id = 0);

/// The keys of a key file's text (format: docs/security.md): lines
/// `lqdg-command-key-v1 <id> <64 hex digits>`, comments (#) and blank lines. Refused, with
/// `name:line:` and the reason: another line, an id out of 1..2^31-1 or given twice, a secret
/// that is not 64 hex digits, more than kMaxKeys keys, no key at all.
[[nodiscard]] Result<std::vector<CommandKey>> parse_key_file(std::string_view text,
                                                             std::string_view name);

/// The key file at `path`: refused if it is not a regular file, is readable or writable by
/// others or writable by its group (mode & 0027: `chmod 640` or `600` fixes it), or does not
/// parse.
[[nodiscard]] Result<std::vector<CommandKey>> load_key_file(const std::string& path);

/// The text of a key file holding `keys`, with a comment saying what it is.
[[nodiscard]] std::string key_file_text(const std::vector<CommandKey>& keys);

/// The operator's key file: $XDG_CONFIG_HOME/lqdg/command.key, else
/// $HOME/.config/lqdg/command.key; "" when neither variable is set.
[[nodiscard]] std::string default_operator_key_path();

struct KeygenOptions {
  std::string path;          ///< the file to write
  std::uint32_t key_id = 0;  ///< 0: random
  std::string group;         ///< chgrp to this group ("": the creator's)
  unsigned mode = 0600;      ///< 0600 or 0640 (nothing for others, no group write)
  bool if_missing = false;   ///< an existing file is left as it is (success)
  bool force = false;        ///< an existing file is replaced
};
struct KeygenResult {
  bool created = false;  ///< false: the file existed and was left (if_missing)
  std::vector<std::uint32_t> ids;  ///< the key ids in the file now
};
/// Writes a new key file: a temporary file in the same directory (O_EXCL, mode 0600), written
/// and fsync'ed, its group and mode set, then renamed over `path` (never a half-written key).
/// Creates the parent directory (0755) if it is missing. Refuses to replace an existing file
/// unless `force`; with `if_missing` an existing one is kept and its ids reported.
[[nodiscard]] Result<KeygenResult> keygen(const KeygenOptions& o);

// ---- the wire ------------------------------------------------------------------------------

/// A command_t's fields without the MAC, as they are on the wire (the MAC covers all of them).
struct CommandFields {
  std::uint32_t key_id = 0;
  std::uint32_t sender = 0;
  std::uint64_t counter = 0;
  std::int64_t utime = 0;       ///< sender's wall clock, µs since the epoch
  std::int8_t request = 0;      ///< lqdg::Request
  std::int8_t controller = -1;  ///< lqdg::ControllerKind, -1 keep
  std::uint8_t set_setpoint = 0;  ///< the raw boolean byte (0 or 1, anything else is refused)
  std::array<double, 3> setpoint{};
};

/// A decoded command_t: its fields and its MAC.
struct WireCommand {
  CommandFields f{};
  std::uint16_t mac_size = 0;
  std::array<std::uint8_t, kCommandMacBytes> mac{};
};

/// The canonical bytes the command MAC covers (lcm/command_t.lcm, docs/security.md).
inline constexpr std::size_t kMaxChannelBytes = 255;
[[nodiscard]] std::vector<std::uint8_t> command_mac_input(const CommandFields& f,
                                                          std::string_view channel);
[[nodiscard]] std::array<std::uint8_t, kCommandMacBytes> command_mac(const CommandFields& f,
                                                                     std::string_view channel,
                                                                     const CommandKey& key);
/// Constant-time check of `mac` (crypto_auth_verify).
[[nodiscard]] bool command_mac_ok(const CommandFields& f, std::string_view channel,
                                  const CommandKey& key, const std::uint8_t* mac, std::size_t n);

/// Decodes a command_t datagram; false if it is not one (wrong type fingerprint, truncated,
/// a MAC longer than kCommandMacBytes, trailing bytes).
[[nodiscard]] bool decode_command(const void* data, std::size_t n, WireCommand& out);
/// Encodes a command_t: with the MAC of `key` over `channel`, or without a MAC (key null).
[[nodiscard]] std::vector<std::uint8_t> encode_command(const CommandFields& f,
                                                       std::string_view channel,
                                                       const CommandKey* key);

// ---- outcomes ------------------------------------------------------------------------------

/// What became of one command: the number in command_ack_t.reason. 0..31 are decided at the
/// boundary (the command reader), 100 + lqdg::Reason by the loop.
enum class CommandOutcome : std::int16_t {
  applied = 0,             ///< accepted: setpoint, controller, heartbeat taken by the loop
  undecodable = 1,         ///< not a command_t (another type, truncated, trailing bytes)
  oversized = 2,           ///< more than kMaxCommandBytes: not decoded
  no_mac = 3,              ///< mac_size 0: unauthenticated
  no_key = 4,              ///< the firmware has no key: it accepts no command
  unknown_key = 5,         ///< key_id is none of the firmware's keys
  bad_mac = 6,             ///< the MAC is wrong (forged, or altered on the way)
  replay = 7,              ///< counter not greater than the last accepted from this sender
  stale = 8,               ///< sender time outside commands.time_window_s of the board's
  before_start = 9,        ///< stamped before this firmware started (a capture from before)
  sender_table_full = 10,  ///< too many senders within the time window
  bad_request = 11,        ///< request is not 0..3
  bad_controller = 12,     ///< controller is not -1..3
  bad_flag = 13,           ///< set_setpoint is neither 0 nor 1
  setpoint_not_finite = 14,
  setpoint_out_of_range = 15,  ///< beyond control.angle_limit_deg (never clamped)
  rate_limited = 16,       ///< over commands.max_rate_hz: refused unchecked
  queue_full = 17,         ///< the loop has 64 commands waiting
  superseded = 18,         ///< an arm or reset overtaken by a later disarm in the same step
  already_disarmed = 19,   ///< accepted: a disarm while DISARMED
  still_failsafe = 20,     ///< accepted: a disarm in FAILSAFE (rotors stopped; reset leaves it)
  loop_base = 100,         ///< 100 + lqdg::Reason: what the loop did with a request
};
inline constexpr int kBoundaryOutcomeCount = 21;  ///< codes 0..20
inline constexpr int kOutcomeSlots = kBoundaryOutcomeCount + kReasonCount;

[[nodiscard]] constexpr CommandOutcome loop_outcome(Reason r) {
  return static_cast<CommandOutcome>(100 + static_cast<int>(r));
}
/// Its name ("replay", "arm_command", ...); "unknown" for a code that is none of them.
[[nodiscard]] const char* to_string(CommandOutcome o);
/// A dense index 0..kOutcomeSlots-1 for counting (-1 for an unknown code).
[[nodiscard]] int outcome_slot(CommandOutcome o);
[[nodiscard]] CommandOutcome outcome_of_slot(int slot);
/// Whether the command was obeyed (applied, arm/disarm/reset done, a harmless disarm).
[[nodiscard]] bool accepted(CommandOutcome o);
/// Whether a refusal happened before the MAC was found right (its answer is rate-limited and
/// cannot be authenticated).
[[nodiscard]] bool unauthenticated_refusal(CommandOutcome o);

/// One command as the loop applies it.
struct CommandUpdate {
  Request request = Request::none;
  bool set_controller = false;
  ControllerKind controller = ControllerKind::lqdg;
  bool set_setpoint = false;
  std::array<double, 3> setpoint{};
};

/// What the firmware counts a command as: its request if any, else a setpoint, a controller
/// switch, or a bare heartbeat.
enum class CommandKind : std::uint8_t { heartbeat, setpoint, controller, arm, disarm, reset };
inline constexpr int kCommandKindCount = 6;
[[nodiscard]] const char* to_string(CommandKind k);
[[nodiscard]] CommandKind kind_of(const CommandUpdate& u);

// ---- replay guard --------------------------------------------------------------------------

/// The last counter accepted from each (key_id, sender), in a fixed table. An entry not heard
/// from for longer than twice the time window (plus a second) may be evicted for a new sender:
/// any packet it could still be replayed with is stale by then.
class ReplayGuard {
 public:
  static constexpr std::size_t kCapacity = 64;
  struct Entry {
    std::uint32_t key_id = 0;
    std::uint32_t sender = 0;
    std::uint64_t counter = 0;       ///< the last accepted
    std::int64_t last_wall_us = 0;   ///< when (the board's clock)
  };

  /// The last accepted counter of (key_id, sender), or 0 if none.
  [[nodiscard]] std::uint64_t last(std::uint32_t key_id, std::uint32_t sender) const;
  /// Records an accepted counter; false if the table is full of senders heard from within
  /// `keep_us` (nothing recorded).
  bool accept(std::uint32_t key_id, std::uint32_t sender, std::uint64_t counter,
              std::int64_t now_wall_us, std::int64_t keep_us);

  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] const Entry& entry(std::size_t i) const { return table_[i]; }
  void clear() { n_ = 0; }

  /// The state file's text (docs/security.md): a header line, then
  /// `<key_id> <sender> <counter> <last_wall_us>` per sender.
  [[nodiscard]] std::string to_text() const;
  /// Replaces the table with a state file's text; `name:line:` and the reason if it is not one.
  [[nodiscard]] Result<void> from_text(std::string_view text, std::string_view name);

 private:
  std::array<Entry, kCapacity> table_{};
  std::size_t n_ = 0;
};

// ---- the verifier --------------------------------------------------------------------------

struct VerifierSettings {
  std::string channel = "LQDG_COMMAND";  ///< the channel the MAC is bound to
  std::vector<CommandKey> keys;          ///< none: every command refused (no_key)
  bool insecure = false;  ///< --insecure-commands: no MAC checked (counters and bounds still)
  double time_window_s = 2.0;           ///< commands.time_window_s
  std::array<double, 3> angle_limit_rad{};  ///< control.angle_limit_deg, in rad
  std::int64_t start_wall_us = 0;       ///< the firmware's start: older commands are refused
};

struct Verdict {
  CommandOutcome outcome = CommandOutcome::undecodable;
  bool decoded = false;          ///< `cmd.f` holds the datagram's fields
  bool key_known = false;        ///< `key_index` names the key of cmd.f.key_id
  std::size_t key_index = 0;
  WireCommand cmd{};
  CommandUpdate update{};        ///< for an accepted command
  std::string detail;            ///< one sentence for the operator (at most 200 bytes)
  [[nodiscard]] bool ok() const { return outcome == CommandOutcome::applied; }
};

class CommandVerifier {
 public:
  explicit CommandVerifier(VerifierSettings s);

  /// Checks one datagram received at `now_wall_us` (the board's CLOCK_REALTIME). With
  /// `within_budget` false (the rate limit is spent) every command but a disarm is refused
  /// unchecked (rate_limited). On success the counter is recorded (a copy is a replay from
  /// then on) and the verdict is `applied`: the command may go to the loop.
  [[nodiscard]] Verdict check(const void* data, std::size_t n, std::int64_t now_wall_us,
                              bool within_budget = true);

  /// The refusals that need no decode, no MAC and no allocation, read at the fixed offsets of
  /// a command_t: oversized, undecodable (another length, type fingerprint or MAC size),
  /// no_mac, no_key, unknown_key — check()'s outcome for such a datagram, found in a few
  /// comparisons. `applied` when none of them applies (check() then decides). The command
  /// reader refuses a flood of such datagrams with this alone: they cost neither the rate
  /// budget (which spares the MAC checks for datagrams that claim a known key) nor a string.
  [[nodiscard]] CommandOutcome quick_refusal(const void* data, std::size_t n) const;

  [[nodiscard]] const VerifierSettings& settings() const { return s_; }
  [[nodiscard]] ReplayGuard& guard() { return guard_; }
  [[nodiscard]] const ReplayGuard& guard() const { return guard_; }
  /// Whether an accepted counter changed since the last call (the state file is due).
  bool take_dirty() {
    const bool d = dirty_;
    dirty_ = false;
    return d;
  }

 private:
  VerifierSettings s_;
  ReplayGuard guard_;
  bool dirty_ = false;
};

/// The answer's canonical MAC input (lcm/command_ack_t.lcm).
struct AckFields {
  std::int64_t t_us = 0;
  std::uint32_t key_id = 0, sender = 0;
  std::uint64_t counter = 0;
  bool accepted = false;
  std::int16_t reason = 0;
  std::int8_t state = 0;
  std::string reason_name;
  std::string detail;
};
[[nodiscard]] std::vector<std::uint8_t> ack_mac_input(const AckFields& a, std::string_view channel);
[[nodiscard]] std::array<std::uint8_t, kCommandMacBytes> ack_mac(const AckFields& a,
                                                                 std::string_view channel,
                                                                 const CommandKey& key);
[[nodiscard]] bool ack_mac_ok(const AckFields& a, std::string_view channel, const CommandKey& key,
                              const std::uint8_t* mac, std::size_t n);

/// A decoded command_ack_t.
struct WireAck {
  AckFields a{};
  std::uint16_t mac_size = 0;
  std::array<std::uint8_t, kCommandMacBytes> mac{};
};
inline constexpr std::size_t kMaxAckBytes = 1024;
/// Decodes a command_ack_t datagram, its lengths checked before the generated decoder sees
/// them (it trusts them); false if it is not one.
[[nodiscard]] bool decode_ack(const void* data, std::size_t n, WireAck& out);
/// Encodes a command_ack_t, with the MAC of `key` over `channel` or none (key null).
[[nodiscard]] std::vector<std::uint8_t> encode_ack(const AckFields& a, std::string_view channel,
                                                   const CommandKey* key);

/// Quotes a text for a message: printable ASCII kept, everything else as \xNN, cut to
/// `max_bytes` with "..." (a hostile value cannot flood or garble the log).
[[nodiscard]] std::string safe_quote(std::string_view text, std::size_t max_bytes = 40);

}  // namespace lqdg::host
