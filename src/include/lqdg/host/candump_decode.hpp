// lqdg-candump's decoder, apart from main() so that tests and the fuzzer drive it directly.
//
// Input: candump's log format (`candump -L`),
//     (1797104428.403154) can0 1404060A#E80F407B82E80FC3
// and, for logs people paste from a terminal, candump's default and `-ta` formats,
//     (1797104428.403154)  can0  1404060A   [8]  E8 0F 40 7B 82 E8 0F C3
//                          can0  1404060A   [8]  E8 0F 40 7B 82 E8 0F C3
// One DroneCAN receiver per interface (lqdg::dronecan::Receiver in monitor mode: every node,
// every destination) reassembles transfers; each complete transfer of a known type becomes one
// JSON object, each frame or line that is not used one `"error"` object. Nothing in the input
// can make it crash, read out of bounds or stop: a line it cannot parse is an error object
// with the line number and (the start of) its text.
//
// Memory is bounded by the options, not by the input: at most `max_interfaces` receivers (a
// fixed table each, about 26 KiB), frames of any further interface name are refused as
// too_many_interfaces; the summary's maps are keyed by type and reason names, a fixed set; a
// line is looked at in place (the caller bounds its length: kMaxLineBytes).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host::candump {

/// One parsed input line.
struct LogFrame {
  std::optional<std::uint64_t> timestamp_us;  ///< none in candump's untimed format
  std::string iface;
  std::uint32_t id = 0;
  bool extended = false;  ///< 29-bit ID (8 hex digits in the log)
  bool remote = false;    ///< RTR
  bool fd = false;        ///< CAN FD (`##`)
  std::uint8_t len = 0;   ///< data bytes (up to 64 for FD)
  std::array<std::uint8_t, 64> data{};
};

/// What a line is: a frame (in `out`), or nothing to decode (blank, a comment).
enum class LineKind : std::uint8_t { frame, skip };

/// Parses one line (without its newline) into `out`; a line that is neither a frame nor blank
/// is an Error saying what was wrong with it.
Result<LineKind> parse_line(std::string_view line, LogFrame& out);

/// Line-level errors, besides the receiver's RxError names and decode failures.
inline constexpr const char* kUnparseable = "unparseable_line";
inline constexpr const char* kNotDronecan = "not_dronecan";  ///< 11-bit ID, RTR, FD, > 8 bytes
inline constexpr const char* kDecodeFailed = "decode_failed";
inline constexpr const char* kTooManyInterfaces = "too_many_interfaces";

/// The longest line lqdg-candump reads whole (candump's longest, a CAN FD frame in the default
/// format with its ASCII column, is under 300 bytes); a longer one is an unparseable_line.
inline constexpr std::size_t kMaxLineBytes = 1024;
/// The default and the largest number of interfaces decoded.
inline constexpr std::size_t kDefaultMaxInterfaces = 16;
inline constexpr std::size_t kMaxInterfaces = 256;

struct Options {
  bool errors = true;    ///< print error objects
  bool unknown = true;   ///< print unknown_type errors (other data types on the bus)
  std::size_t max_text = 120;  ///< characters of an unparseable line quoted in its error
  /// interfaces decoded (one receiver each); frames of others are too_many_interfaces errors
  std::size_t max_interfaces = kDefaultMaxInterfaces;
};

struct Summary {
  std::uint64_t lines = 0;
  std::uint64_t frames = 0;  ///< lines that were CAN frames
  std::uint64_t transfers = 0;
  std::map<std::string, std::uint64_t> by_type;   ///< transfers decoded, by type name
  std::map<std::string, std::uint64_t> by_error;  ///< frames/lines/transfers refused, by reason
  std::uint64_t evicted = 0;    ///< transfers dropped for room (receiver table full)
  std::uint64_t timed_out = 0;  ///< transfers whose end never came within 2 s
  std::uint64_t abandoned = 0;  ///< transfers cut off by a new start from the same source
  std::uint64_t unfinished = 0; ///< transfers still in progress at the end of the input
  [[nodiscard]] std::uint64_t errors() const;
};

/// The human summary printed on stderr at the end.
std::string format_summary(const Summary& s);

class Decoder {
 public:
  explicit Decoder(Options opt = {});
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;

  /// Feeds one line (trailing '\r' / '\n' ignored). Returns the JSON objects it produced, in
  /// order: none for a frame that is part of a transfer in progress, one for a completed
  /// transfer or an error.
  nlohmann::ordered_json feed(std::string_view line);
  /// Counts a line that was too long to be read whole (`start`: its first bytes, `length`:
  /// its length) and returns its unparseable_line error.
  nlohmann::ordered_json feed_too_long(std::string_view start, std::size_t length);

  /// Counters so far, with the receivers' evictions and timeouts folded in.
  [[nodiscard]] Summary summary() const;

 private:
  using Rx = dronecan::Receiver<64, dronecan::kMaxPayload, 8>;
  /// The interface's receiver; nullptr when max_interfaces others already have one.
  Rx* receiver(const std::string& iface);
  nlohmann::ordered_json transfer_json(const LogFrame& f, const dronecan::RxTransfer& t);
  void error(nlohmann::ordered_json& out, nlohmann::ordered_json e, const std::string& reason);
  nlohmann::ordered_json unparseable(std::string_view line, const std::string& reason);

  Options opt_;
  Summary summary_;
  std::map<std::string, std::unique_ptr<Rx>> rx_;
};

/// The transfer's fields as JSON with the DSDL names (nested types as objects; float16 values
/// as numbers, non-finite ones as the strings "nan", "inf", "-inf"). Null on a decode failure,
/// with the reason in `status`.
nlohmann::ordered_json decode_fields(const dronecan::RxTransfer& t,
                                     dronecan::DecodeStatus& status);

}  // namespace lqdg::host::candump
