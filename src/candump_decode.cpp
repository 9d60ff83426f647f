#include "lqdg/host/candump_decode.hpp"

#include <cmath>
#include <cstdio>
#include <span>

namespace lqdg::host::candump {
namespace dc = lqdg::dronecan;
using json = nlohmann::ordered_json;

// ----------------------------------------------------------------------------------------------
// Line parser

namespace {

constexpr bool is_space(char c) { return c == ' ' || c == '\t'; }

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Splits off the next whitespace-separated token of `s`.
std::string_view next_token(std::string_view& s) {
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  std::size_t j = i;
  while (j < s.size() && !is_space(s[j])) ++j;
  const std::string_view tok = s.substr(i, j - i);
  s.remove_prefix(j);
  return tok;
}

/// "(seconds.fraction)": microseconds (fraction digits past the sixth are dropped).
bool parse_timestamp(std::string_view s, std::uint64_t& us) {
  const std::size_t dot = s.find('.');
  const std::string_view whole = s.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? std::string_view{} : s.substr(dot + 1);
  if (whole.empty() || whole.size() > 12) return false;  // up to year ~33658 in seconds
  std::uint64_t sec = 0;
  for (const char c : whole) {
    if (c < '0' || c > '9') return false;
    sec = sec * 10U + static_cast<std::uint64_t>(c - '0');
  }
  if (dot != std::string_view::npos && (frac.empty() || frac.size() > 9)) return false;
  std::uint64_t micro = 0;
  for (std::size_t i = 0; i < frac.size(); ++i) {
    const char c = frac[i];
    if (c < '0' || c > '9') return false;
    if (i < 6) micro = micro * 10U + static_cast<std::uint64_t>(c - '0');
  }
  for (std::size_t i = frac.size(); i < 6; ++i) micro *= 10U;
  us = sec * 1'000'000U + micro;
  return true;
}

/// A CAN ID as candump prints it: 3 hex digits (11-bit) or 8 (29-bit, possibly with the
/// error flag).
bool parse_id(std::string_view s, LogFrame& f) {
  if (s.size() != 3 && s.size() != 8) return false;
  std::uint32_t id = 0;
  for (const char c : s) {
    const int d = hex_digit(c);
    if (d < 0) return false;
    id = (id << 4) | static_cast<std::uint32_t>(d);
  }
  f.id = id;
  f.extended = s.size() == 8;
  return true;
}

/// Hex bytes, optionally separated by '.', into f.data (at most `max`).
const char* parse_hex_bytes(std::string_view s, std::size_t max, LogFrame& f) {
  std::size_t n = 0;
  int high = -1;
  for (const char c : s) {
    if (c == '.') {
      if (high >= 0) return "a '.' inside a byte";
      continue;
    }
    const int d = hex_digit(c);
    if (d < 0) return "a data byte that is not hex";
    if (high < 0) {
      high = d;
      continue;
    }
    if (n >= max) return max == 8 ? "more than 8 data bytes" : "more than 64 data bytes";
    f.data[n++] = static_cast<std::uint8_t>((high << 4) | d);
    high = -1;
  }
  if (high >= 0) return "an odd number of hex digits";
  f.len = static_cast<std::uint8_t>(n);
  return nullptr;
}

Error bad(const char* why) { return Error{why}; }

}  // namespace

Result<LineKind> parse_line(std::string_view line, LogFrame& out) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || is_space(line.back()))) {
    line.remove_suffix(1);
  }
  std::size_t lead = 0;
  while (lead < line.size() && is_space(line[lead])) ++lead;
  line.remove_prefix(lead);
  if (line.empty() || line.front() == '#') return LineKind::skip;

  out = LogFrame{};
  if (line.front() == '(') {
    const std::size_t close = line.find(')');
    if (close == std::string_view::npos) return bad("timestamp without ')'");
    std::uint64_t us = 0;
    if (!parse_timestamp(line.substr(1, close - 1), us)) return bad("timestamp not seconds.micro");
    out.timestamp_us = us;
    line.remove_prefix(close + 1);
  }
  const std::string_view iface = next_token(line);
  if (iface.empty()) return bad("no interface");
  if (iface.size() > 32) return bad("interface name longer than 32 characters");
  out.iface = std::string(iface);
  const std::string_view frame = next_token(line);
  if (frame.empty()) return bad("no frame");

  const std::size_t hash = frame.find('#');
  if (hash != std::string_view::npos) {
    // Log format: ID#DATA, ID#R[len], ID##<flags>DATA; an optional T/R direction mark after it.
    if (!parse_id(frame.substr(0, hash), out)) return bad("CAN ID not 3 or 8 hex digits");
    std::string_view rest = frame.substr(hash + 1);
    const char* why = nullptr;
    if (!rest.empty() && rest.front() == '#') {
      out.fd = true;
      if (rest.size() < 2 || hex_digit(rest[1]) < 0) return bad("CAN FD frame without flags");
      why = parse_hex_bytes(rest.substr(2), 64, out);
    } else if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
      out.remote = true;
      rest.remove_prefix(1);
      if (rest.size() > 1 || (rest.size() == 1 && (rest[0] < '0' || rest[0] > '8'))) {
        return bad("remote frame length not 0..8");
      }
      out.len = rest.empty() ? 0 : static_cast<std::uint8_t>(rest[0] - '0');
    } else {
      why = parse_hex_bytes(rest, 8, out);
    }
    if (why != nullptr) return bad(why);
    const std::string_view extra = next_token(line);
    if (!extra.empty() && extra != "T" && extra != "R") return bad("text after the frame");
    if (!next_token(line).empty()) return bad("text after the frame");
    return LineKind::frame;
  }

  // Default format: ID [len] bytes...  (or "remote request")
  const std::string_view dlc = next_token(line);
  if (dlc.size() < 3 || dlc.size() > 4 || dlc.front() != '[' || dlc.back() != ']') {
    return bad("not a candump frame (neither ID#data nor ID [len] data)");
  }
  if (!parse_id(frame, out)) return bad("CAN ID not 3 or 8 hex digits");
  unsigned n = 0;
  for (const char c : dlc.substr(1, dlc.size() - 2)) {
    if (c < '0' || c > '9') return bad("length not a number");
    n = n * 10U + static_cast<unsigned>(c - '0');
  }
  if (n > 64) return bad("length over 64");
  out.fd = dlc.size() == 4;  // candump prints FD lengths with two digits
  std::string_view rest = line;
  if (next_token(rest) == "remote") {
    out.remote = true;
    out.len = static_cast<std::uint8_t>(n);
    return LineKind::frame;
  }
  for (unsigned i = 0; i < n; ++i) {
    const std::string_view b = next_token(line);
    if (b.size() != 2 || hex_digit(b[0]) < 0 || hex_digit(b[1]) < 0) {
      return bad("fewer data bytes than its length");
    }
    out.data[i] = static_cast<std::uint8_t>((hex_digit(b[0]) << 4) | hex_digit(b[1]));
  }
  out.len = static_cast<std::uint8_t>(n);
  if (n > 8 && !out.fd) return bad("more than 8 data bytes");
  // Whatever follows (candump -a prints the bytes as ASCII in quotes) is not the frame's.
  return LineKind::frame;
}

// ----------------------------------------------------------------------------------------------
// Fields

namespace {

json number(float f) {
  if (std::isnan(f)) return "nan";
  if (std::isinf(f)) return f > 0 ? "inf" : "-inf";
  return static_cast<double>(f);  // float16 values are exact in float and in double
}
template <std::size_t N>
json numbers(const std::array<float, N>& a) {
  json j = json::array();
  for (const float f : a) j.push_back(number(f));
  return j;
}
template <std::size_t N>
json numbers(const dc::BoundedArray<float, N>& a) {
  json j = json::array();
  for (const float f : a.view()) j.push_back(number(f));
  return j;
}
json node_status(const dc::NodeStatus& s) {
  return json{{"uptime_sec", s.uptime_sec},
              {"health", s.health},
              {"mode", s.mode},
              {"sub_mode", s.sub_mode},
              {"vendor_specific_status_code", s.vendor_specific_status_code}};
}
template <typename M>
bool is(const dc::RxTransfer& t) {
  return t.meta.kind == M::kType.kind && t.meta.data_type_id == M::kType.id;
}

std::string hex(std::span<const std::uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  s.reserve(bytes.size() * 2);
  for (const std::uint8_t b : bytes) {
    s.push_back(kDigits[b >> 4]);
    s.push_back(kDigits[b & 0xF]);
  }
  return s;
}

std::string id_hex(std::uint32_t id, bool extended) {
  char buf[12];
  std::snprintf(buf, sizeof buf, extended ? "%08X" : "%03X", static_cast<unsigned>(id));
  return buf;
}

}  // namespace

json decode_fields(const dc::RxTransfer& t, dc::DecodeStatus& status) {
  status = dc::DecodeStatus::wrong_type;
  if (is<dc::RawCommand>(t)) {
    dc::RawCommand m;
    status = dc::decode_transfer(t, m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    json cmd = json::array();
    for (const std::int32_t c : m.cmd.view()) cmd.push_back(c);
    return json{{"cmd", cmd}};
  }
  if (is<dc::EscStatusMessage>(t)) {
    dc::EscStatusMessage m;
    status = dc::decode_transfer(t, m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    return json{{"error_count", m.error_count}, {"voltage", number(m.voltage)},
                {"current", number(m.current)},  {"temperature", number(m.temperature)},
                {"rpm", m.rpm},                  {"power_rating_pct", m.power_rating_pct},
                {"esc_index", m.esc_index}};
  }
  if (is<dc::AhrsSolution>(t)) {
    dc::AhrsSolution m;
    status = dc::decode_transfer(t, m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    return json{{"timestamp", json{{"usec", m.timestamp_usec}}},
                {"orientation_xyzw", numbers(m.orientation_xyzw)},
                {"orientation_covariance", numbers(m.orientation_covariance)},
                {"angular_velocity", numbers(m.angular_velocity)},
                {"angular_velocity_covariance", numbers(m.angular_velocity_covariance)},
                {"linear_acceleration", numbers(m.linear_acceleration)},
                {"linear_acceleration_covariance", numbers(m.linear_acceleration_covariance)}};
  }
  if (is<dc::NodeStatus>(t)) {
    dc::NodeStatus m;
    status = dc::decode_transfer(t, m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    return node_status(m);
  }
  if (is<dc::GetNodeInfoRequest>(t)) {
    dc::GetNodeInfoRequest m;
    status = dc::decode_transfer(t, m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    return json::object();
  }
  if (is<dc::GetNodeInfoResponse>(t)) {
    auto m = std::make_unique<dc::GetNodeInfoResponse>();
    status = dc::decode_transfer(t, *m);
    if (status != dc::DecodeStatus::ok) return nullptr;
    const auto& sw = m->software_version;
    const auto& hw = m->hardware_version;
    json uid = json::array();
    for (const std::uint8_t b : hw.unique_id) uid.push_back(b);
    json coa = json::array();
    for (const std::uint8_t b : hw.certificate_of_authenticity.view()) coa.push_back(b);
    std::string name;
    for (const std::uint8_t b : m->name.view()) name.push_back(static_cast<char>(b));
    return json{{"status", node_status(m->status)},
                {"software_version", json{{"major", sw.major},
                                          {"minor", sw.minor},
                                          {"optional_field_flags", sw.optional_field_flags},
                                          {"vcs_commit", sw.vcs_commit},
                                          {"image_crc", sw.image_crc}}},
                {"hardware_version", json{{"major", hw.major},
                                          {"minor", hw.minor},
                                          {"unique_id", uid},
                                          {"certificate_of_authenticity", coa}}},
                {"name", name}};
  }
  return nullptr;
}

// ----------------------------------------------------------------------------------------------
// Decoder

std::uint64_t Summary::errors() const {
  std::uint64_t n = 0;
  for (const auto& [k, v] : by_error) n += v;
  return n;
}

std::string format_summary(const Summary& s) {
  std::string out = "lqdg-candump: " + std::to_string(s.lines) + " lines, " +
                    std::to_string(s.frames) + " frames, " + std::to_string(s.transfers) +
                    " transfers, " + std::to_string(s.errors()) + " errors\n";
  auto list = [&](const char* what, const std::map<std::string, std::uint64_t>& m) {
    if (m.empty()) return;
    out += "  ";
    out += what;
    for (const auto& [k, v] : m) out += "\n    " + k + " " + std::to_string(v);
    out += "\n";
  };
  list("transfers by type:", s.by_type);
  list("errors by reason:", s.by_error);
  if (s.evicted + s.timed_out + s.abandoned + s.unfinished > 0) {
    out += "  incomplete transfers: " + std::to_string(s.evicted) + " evicted (table full), " +
           std::to_string(s.timed_out) + " timed out (2 s), " + std::to_string(s.abandoned) +
           " cut off by a new start, " + std::to_string(s.unfinished) + " unfinished at the end\n";
  }
  return out;
}

Decoder::Decoder(Options opt) : opt_(opt) {}
Decoder::~Decoder() = default;

Decoder::Rx* Decoder::receiver(const std::string& iface) {
  auto it = rx_.find(iface);
  if (it != rx_.end()) return it->second.get();
  if (rx_.size() >= opt_.max_interfaces) return nullptr;
  auto rx = std::make_unique<Rx>(Rx::Monitor{});
  (void)rx->subscribe(dc::RawCommand::kType);
  (void)rx->subscribe(dc::EscStatusMessage::kType);
  (void)rx->subscribe(dc::AhrsSolution::kType);
  (void)rx->subscribe(dc::NodeStatus::kType);
  (void)rx->subscribe(dc::GetNodeInfoRequest::kType);
  (void)rx->subscribe(dc::GetNodeInfoResponse::kType);
  Rx* ref = rx.get();
  rx_.emplace(iface, std::move(rx));
  return ref;
}

void Decoder::error(json& out, json e, const std::string& reason) {
  ++summary_.by_error[reason];
  if (!opt_.errors) return;
  if (reason == dc::to_string(dc::RxError::unknown_type) && !opt_.unknown) return;
  out.push_back(std::move(e));
}

json Decoder::transfer_json(const LogFrame& f, const dc::RxTransfer& t) {
  const dc::TransferMeta& m = t.meta;
  json j;
  j["t"] = f.timestamp_us ? json(static_cast<double>(t.timestamp_us) / 1e6) : json(nullptr);
  j["iface"] = f.iface;
  j["type"] = t.type->name;
  j["dtid"] = m.data_type_id;
  j["src"] = m.source;
  j["dst"] = m.kind == dc::TransferKind::message ? json(nullptr) : json(m.destination);
  j["tid"] = m.transfer_id;
  j["prio"] = m.priority;
  return j;
}

json Decoder::unparseable(std::string_view line, const std::string& reason) {
  json out = json::array();
  std::size_t a = 0;
  while (a < line.size() && is_space(line[a])) ++a;
  std::string_view text = line.substr(a, opt_.max_text);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  error(out,
        json{{"t", nullptr},
             {"line", summary_.lines},
             {"error", kUnparseable},
             {"reason", reason},
             {"text", std::string(text)}},
        kUnparseable);
  return out;
}

json Decoder::feed_too_long(std::string_view start, std::size_t length) {
  ++summary_.lines;
  return unparseable(start, "line of " + std::to_string(length) + " bytes, longer than the " +
                                std::to_string(kMaxLineBytes) + " a candump line can be");
}

json Decoder::feed(std::string_view line) {
  json out = json::array();
  ++summary_.lines;
  LogFrame f;
  const Result<LineKind> pr = parse_line(line, f);
  if (pr.ok() && *pr == LineKind::skip) return out;
  if (!pr.ok()) return unparseable(line, pr.message());
  ++summary_.frames;
  const json t = f.timestamp_us ? json(static_cast<double>(*f.timestamp_us) / 1e6) : json(nullptr);
  const char* not_dronecan = nullptr;
  if (!f.extended) not_dronecan = "11-bit CAN ID";
  else if (f.id > dc::kCanExtendedIdMask) not_dronecan = "error frame";
  else if (f.remote) not_dronecan = "remote frame";
  else if (f.fd) not_dronecan = "CAN FD frame";
  if (not_dronecan != nullptr) {
    error(out,
          json{{"t", t},
               {"iface", f.iface},
               {"line", summary_.lines},
               {"error", kNotDronecan},
               {"reason", not_dronecan},
               {"id", id_hex(f.id, f.extended)}},
          kNotDronecan);
    return out;
  }

  Rx* const found = receiver(f.iface);
  if (found == nullptr) {
    error(out,
          json{{"t", t},
               {"iface", f.iface},
               {"line", summary_.lines},
               {"error", kTooManyInterfaces},
               {"reason", "more than " + std::to_string(opt_.max_interfaces) +
                              " interfaces in the log (--max-interfaces)"},
               {"id", id_hex(f.id, f.extended)}},
          kTooManyInterfaces);
    return out;
  }
  Rx& rx = *found;
  const dc::RxResult r = rx.accept(f.timestamp_us.value_or(0), f.id, f.data.data(), f.len);
  if (r.status == dc::RxStatus::incomplete) return out;
  if (r.status == dc::RxStatus::rejected) {
    const dc::TransferMeta m = dc::parse_can_id(f.id);
    json e{{"t", t},
           {"iface", f.iface},
           {"line", summary_.lines},
           {"error", dc::to_string(r.error)},
           {"id", id_hex(f.id, true)},
           {"dtid", m.data_type_id},
           {"src", m.source},
           {"dst", m.kind == dc::TransferKind::message ? json(nullptr) : json(m.destination)}};
    if (f.len > 0) e["tid"] = f.data[f.len - 1U] & dc::tail::kTransferIdMask;
    error(out, std::move(e), dc::to_string(r.error));
    return out;
  }
  const dc::RxTransfer& tr = rx.transfer();
  dc::DecodeStatus st = dc::DecodeStatus::ok;
  json fields = decode_fields(tr, st);
  json j = transfer_json(f, tr);
  if (st != dc::DecodeStatus::ok) {
    json e{{"t", j["t"]},
           {"iface", f.iface},
           {"line", summary_.lines},
           {"error", kDecodeFailed},
           {"reason", dc::kDecodeStatusNames[static_cast<std::size_t>(st)]},
           {"type", j["type"]},
           {"dtid", j["dtid"]},
           {"src", j["src"]},
           {"dst", j["dst"]},
           {"tid", j["tid"]},
           {"payload", hex(tr.payload)}};
    error(out, std::move(e), kDecodeFailed);
    return out;
  }
  ++summary_.transfers;
  ++summary_.by_type[tr.type->name];
  j["fields"] = std::move(fields);
  out.push_back(std::move(j));
  return out;
}

Summary Decoder::summary() const {
  Summary s = summary_;
  for (const auto& [iface, rx] : rx_) {
    s.evicted += rx->counters().evicted;
    s.timed_out += rx->counters().timed_out;
    s.abandoned += rx->counters().abandoned;
    s.unfinished += rx->transfers_in_flight();
  }
  return s;
}

}  // namespace lqdg::host::candump
