// Authentication of operator commands (command_auth.hpp; docs/security.md).
#include "lqdg/host/command_auth.hpp"

#include <fcntl.h>
#include <grp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include <sodium.h>

#include "lqdg/base/units.hpp"
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/text_format.hpp"
#include "lqdg_lcm/command_ack_t.hpp"
#include "lqdg_lcm/command_t.hpp"

static_assert(crypto_auth_KEYBYTES == lqdg::host::kCommandKeyBytes);
static_assert(crypto_auth_BYTES == lqdg::host::kCommandMacBytes);

namespace lqdg::host {
namespace {

constexpr std::string_view kKeyTag = "lqdg-command-key-v1";
constexpr std::string_view kCountersTag = "lqdg-command-counters-v1";
constexpr std::string_view kCommandDomain = "lqdg-command-v1";
constexpr std::string_view kAckDomain = "lqdg-command-ack-v1";
constexpr std::uint32_t kMaxKeyId = 0x7fffffffU;

void put_u8(std::vector<std::uint8_t>& b, std::uint8_t v) { b.push_back(v); }
void put_be(std::vector<std::uint8_t>& b, std::uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_bytes(std::vector<std::uint8_t>& b, std::string_view s) {
  b.insert(b.end(), s.begin(), s.end());
}
void put_channel(std::vector<std::uint8_t>& b, std::string_view channel) {
  const std::string_view c = channel.substr(0, kMaxChannelBytes);
  put_u8(b, static_cast<std::uint8_t>(c.size()));
  put_bytes(b, c);
}
std::uint64_t double_bits(double d) {
  std::uint64_t u = 0;
  std::memcpy(&u, &d, sizeof u);
  return u;
}

/// Splits `line` at blanks into at most `n` words; the count found.
std::size_t words(std::string_view line, std::string_view* out, std::size_t n) {
  std::size_t k = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (k == n) return n + 1;  // too many
    out[k++] = line.substr(i, j - i);
    i = j;
  }
  return k;
}

template <typename T>
bool parse_uint(std::string_view s, T& out) {
  if (s.empty() || s.size() > 20) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}
bool parse_int64(std::string_view s, std::int64_t& out) {
  if (s.empty() || s.size() > 21) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string errno_text(int e) { return std::strerror(e); }

}  // namespace

Result<void> crypto_init() {
  static std::once_flag once;
  static int rc = 0;
  std::call_once(once, [] { rc = sodium_init(); });
  if (rc < 0) return error("libsodium cannot start (sodium_init failed: no entropy source?)");
  return ok();
}

// ---- keys ----------------------------------------------------------------------------------

CommandKey generate_key(std::uint32_t id) {
  (void)crypto_init();
  CommandKey k;
  k.id = id != 0 ? id : 1U + randombytes_uniform(kMaxKeyId);
  crypto_auth_keygen(k.secret.data());
  return k;
}

Result<std::vector<CommandKey>> parse_key_file(std::string_view text, std::string_view name) {
  std::vector<CommandKey> keys;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    ++line_no;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string where = std::string(name) + ":" + std::to_string(line_no) + ": ";
    std::string_view w[4];
    const std::size_t n = words(line, w, 3);
    if (n == 0 || w[0][0] == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (n != 3 || w[0] != kKeyTag) {
      return error(where + "not a key line: expected `" + std::string(kKeyTag) +
                   " <id> <64 hex digits>` (lqdg-cmd keygen writes them)");
    }
    CommandKey k;
    // Decimal digits only, no sign, no leading zero (is 010 ten or eight?), as keygen writes.
    if (!parse_uint(w[1], k.id) || k.id == 0 || k.id > kMaxKeyId || w[1][0] == '0') {
      return error(where + "key id " + safe_quote(w[1]) +
                   " is not an integer in 1..2147483647 (decimal, no sign or leading zero)");
    }
    for (const CommandKey& o : keys) {
      if (o.id == k.id) return error(where + "key id " + std::to_string(k.id) + " is given twice");
    }
    std::size_t bin_len = 0;
    const char* hex_end = nullptr;
    if (w[2].size() != 2 * kCommandKeyBytes ||
        sodium_hex2bin(k.secret.data(), k.secret.size(), w[2].data(), w[2].size(), nullptr,
                       &bin_len, &hex_end) != 0 ||
        bin_len != kCommandKeyBytes || hex_end != w[2].data() + w[2].size()) {
      return error(where + "the secret is not 64 hex digits (a 32-byte key)");
    }
    bool all_zero = true;
    for (std::uint8_t b : k.secret) all_zero = all_zero && b == 0;
    if (all_zero) {
      return error(where + "the secret is all zeros: a placeholder, not a key (lqdg-cmd keygen "
                           "makes one)");
    }
    if (keys.size() == kMaxKeys) {
      return error(where + "more than " + std::to_string(kMaxKeys) + " keys");
    }
    keys.push_back(k);
    if (end == text.size()) break;
  }
  if (keys.empty()) {
    return error(std::string(name) + ": holds no key (lqdg-cmd keygen writes one)");
  }
  return keys;
}

Result<std::vector<CommandKey>> load_key_file(const std::string& path) {
  if (const Result<void> c = crypto_init(); !c) return c.error();
  // One open: the mode and owner checked are those of the inode read (read_text_file refuses
  // directories, FIFOs, devices, sockets, empty and oversized files before reading).
  OpenedFileInfo info;
  Result<std::string> text = read_text_file(path, "key file", kMaxKeyFileBytes, info);
  if (!text) return text.error();
  const auto wipe = [&text] { sodium_memzero(text->data(), text->size()); };
  if ((info.mode & 0027) != 0) {
    wipe();
    return error(quoted_path(path) + ": the key file is " +
                 std::string((info.mode & 0007) != 0 ? "open to others" : "writable by its group") +
                 format(" (mode %04o): anyone who can read it can command the rig. chmod 640 (or "
                        "600) it, and make a new key (lqdg-cmd keygen) if it may have been read",
                        info.mode));
  }
  // As sshd's StrictModes: a file that another (non-root) user owns can be changed by them.
  const auto me = static_cast<unsigned>(::geteuid());
  if (info.uid != 0 && info.uid != me) {
    wipe();
    return error(quoted_path(path) + format(": the key file belongs to user %u, neither you (%u) "
                                            "nor root: its owner can change it (chown it, or "
                                            "make your own with lqdg-cmd keygen)",
                                            info.uid, me));
  }
  Result<std::vector<CommandKey>> keys = parse_key_file(*text, quoted_path(path));
  wipe();
  return keys;
}

std::string key_file_text(const std::vector<CommandKey>& keys) {
  std::string s =
      "# lqdg operator command key (lqdg-cmd keygen; docs/security.md). Keep it secret: anyone\n"
      "# who has it can arm the rig. Mode 0600 (an operator) or 0640 root:<firmware group>.\n"
      "# One key per line; while rotating, the firmware's file holds the old and the new key.\n";
  for (const CommandKey& k : keys) {
    char hex[2 * kCommandKeyBytes + 1];
    sodium_bin2hex(hex, sizeof hex, k.secret.data(), k.secret.size());
    s += std::string(kKeyTag) + " " + std::to_string(k.id) + " " + hex + "\n";
    sodium_memzero(hex, sizeof hex);
  }
  return s;
}

std::string default_operator_key_path() {
  const char* xdg = std::getenv("XDG_CONFIG_HOME");
  if (xdg != nullptr && xdg[0] == '/') return std::string(xdg) + "/lqdg/command.key";
  const char* home = std::getenv("HOME");
  if (home != nullptr && home[0] == '/') return std::string(home) + "/.config/lqdg/command.key";
  return "";
}

Result<KeygenResult> keygen(const KeygenOptions& o) {
  if (const Result<void> c = crypto_init(); !c) return c.error();
  if (o.path.empty()) return error("keygen: no file to write (give --out PATH)");
  if ((o.mode & ~0777U) != 0 || (o.mode & 0027U) != 0 || (o.mode & 0600U) != 0600U) {
    return error(format("keygen: mode %04o would let others read the key or its group change it; "
                        "use 600 or 640",
                        o.mode));
  }
  if (o.key_id > kMaxKeyId) return error("keygen: --key-id must be in 1..2147483647");
  KeygenResult res;
  struct stat st {};
  if (::lstat(o.path.c_str(), &st) == 0) {
    if (o.if_missing && !o.force) {
      Result<std::vector<CommandKey>> keys = load_key_file(o.path);
      if (!keys) return error(keys.message() + " (it exists; keygen --if-missing leaves it)");
      for (const CommandKey& k : *keys) res.ids.push_back(k.id);
      return res;
    }
    if (!o.force) {
      return error(o.path + ": exists; keygen never overwrites a key (--force replaces it, "
                            "--if-missing keeps it)");
    }
    // --force replaces a key file, nothing else: not a directory, a device (as root, a rename
    // over /dev/null would replace it), a FIFO, a socket, or a symbolic link.
    if (!S_ISREG(st.st_mode)) {
      return error(quoted_path(o.path) + ": is " +
                   (S_ISDIR(st.st_mode)   ? "a directory"
                    : S_ISLNK(st.st_mode) ? "a symbolic link"
                    : S_ISFIFO(st.st_mode) ? "a FIFO"
                    : S_ISSOCK(st.st_mode) ? "a socket"
                                           : "a device") +
                   ", not a key file: keygen --force replaces only a regular file");
    }
  }
  gid_t gid = static_cast<gid_t>(-1);
  if (!o.group.empty()) {
    const struct group* g = ::getgrnam(o.group.c_str());
    if (g == nullptr) return error("keygen: --group " + safe_quote(o.group) + ": no such group");
    gid = g->gr_gid;
  }
  const std::filesystem::path target(o.path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) {
    std::filesystem::create_directories(dir, ec);
    if (ec) return error(dir.string() + ": cannot create the key's directory: " + ec.message());
  }
  const CommandKey key = generate_key(o.key_id);
  std::string text = key_file_text({key});
  std::string tmp = (dir / ("." + target.filename().string() + ".XXXXXX")).string();
  std::vector<char> tmpl(tmp.begin(), tmp.end());
  tmpl.push_back('\0');
  const int fd = ::mkstemp(tmpl.data());  // O_EXCL, mode 0600
  if (fd < 0) return error(dir.string() + ": cannot write a key there: " + errno_text(errno));
  tmp = tmpl.data();
  const auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    sodium_memzero(text.data(), text.size());
    return error(o.path + ": " + what + ": " + errno_text(e));
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return fail("cannot write the key");
    done += static_cast<std::size_t>(w);
  }
  if (gid != static_cast<gid_t>(-1) && ::fchown(fd, static_cast<uid_t>(-1), gid) != 0) {
    return fail("cannot give the key to group " + safe_quote(o.group));
  }
  if (::fchmod(fd, static_cast<mode_t>(o.mode)) != 0) return fail("cannot set the key's mode");
  if (::fsync(fd) != 0) return fail("cannot sync the key to disk");
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    return error(o.path + ": cannot close the key: " + errno_text(errno));
  }
  sodium_memzero(text.data(), text.size());
  if (::rename(tmp.c_str(), o.path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return error(o.path + ": cannot put the key in place: " + errno_text(e));
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  res.created = true;
  res.ids.push_back(key.id);
  return res;
}

// ---- the wire ------------------------------------------------------------------------------

std::vector<std::uint8_t> command_mac_input(const CommandFields& f, std::string_view channel) {
  std::vector<std::uint8_t> b;
  b.reserve(kCommandDomain.size() + 1 + channel.size() + 52);
  put_bytes(b, kCommandDomain);
  put_channel(b, channel);
  put_be(b, f.key_id, 4);
  put_be(b, f.sender, 4);
  put_be(b, f.counter, 8);
  put_be(b, static_cast<std::uint64_t>(f.utime), 8);
  put_u8(b, static_cast<std::uint8_t>(f.request));
  put_u8(b, static_cast<std::uint8_t>(f.controller));
  put_u8(b, f.set_setpoint);
  for (double d : f.setpoint) put_be(b, double_bits(d), 8);
  return b;
}

namespace {

// The one place a MAC is made or checked (commands and answers alike).
std::array<std::uint8_t, kCommandMacBytes> mac_of(const std::vector<std::uint8_t>& in,
                                                  const CommandKey& key) {
  std::array<std::uint8_t, kCommandMacBytes> mac{};
  crypto_auth(mac.data(), in.data(), in.size(), key.secret.data());
  return mac;
}

bool mac_matches(const std::vector<std::uint8_t>& in, const CommandKey& key,
                 const std::uint8_t* mac, std::size_t n) {
  return n == kCommandMacBytes &&
         crypto_auth_verify(mac, in.data(), in.size(), key.secret.data()) == 0;
}

}  // namespace

std::array<std::uint8_t, kCommandMacBytes> command_mac(const CommandFields& f,
                                                       std::string_view channel,
                                                       const CommandKey& key) {
  return mac_of(command_mac_input(f, channel), key);
}

bool command_mac_ok(const CommandFields& f, std::string_view channel, const CommandKey& key,
                    const std::uint8_t* mac, std::size_t n) {
  return n == kCommandMacBytes && mac_matches(command_mac_input(f, channel), key, mac, n);
}

bool decode_command(const void* data, std::size_t n, WireCommand& out) {
  // The generated decoder trusts mac_size (a negative one would resize the vector to ~2^64):
  // it is read and bounded here first. Layout: 8-byte fingerprint, 51 bytes of fixed fields,
  // the int16 mac_size at offset 59, then the MAC.
  constexpr std::size_t kMacSizeAt = 59;
  if (data == nullptr || n < kMacSizeAt + 2 || n > kMaxCommandBytes) return false;
  const auto* p = static_cast<const std::uint8_t*>(data);
  const auto mac_size = static_cast<std::int16_t>((p[kMacSizeAt] << 8) | p[kMacSizeAt + 1]);
  if (mac_size < 0 || static_cast<std::size_t>(mac_size) > kCommandMacBytes) return false;
  lqdg_lcm::command_t m{};
  const int used = m.decode(data, 0, static_cast<int>(n));
  if (used < 0 || static_cast<std::size_t>(used) != n) return false;
  out = WireCommand{};
  out.f.key_id = static_cast<std::uint32_t>(m.key_id);
  out.f.sender = static_cast<std::uint32_t>(m.sender);
  out.f.counter = static_cast<std::uint64_t>(m.counter);
  out.f.utime = m.utime;
  out.f.request = m.request;
  out.f.controller = m.controller;
  out.f.set_setpoint = static_cast<std::uint8_t>(m.set_setpoint);
  for (int i = 0; i < 3; ++i) out.f.setpoint[static_cast<std::size_t>(i)] = m.setpoint_rad[i];
  out.mac_size = static_cast<std::uint16_t>(m.mac_size);
  for (std::size_t i = 0; i < out.mac_size; ++i) out.mac[i] = static_cast<std::uint8_t>(m.mac[i]);
  return true;
}

std::vector<std::uint8_t> encode_command(const CommandFields& f, std::string_view channel,
                                         const CommandKey* key) {
  lqdg_lcm::command_t m{};
  m.key_id = static_cast<std::int32_t>(f.key_id);
  m.sender = static_cast<std::int32_t>(f.sender);
  m.counter = static_cast<std::int64_t>(f.counter);
  m.utime = f.utime;
  m.request = f.request;
  m.controller = f.controller;
  m.set_setpoint = static_cast<std::int8_t>(f.set_setpoint);
  for (int i = 0; i < 3; ++i) m.setpoint_rad[i] = f.setpoint[static_cast<std::size_t>(i)];
  if (key != nullptr) {
    const auto mac = command_mac(f, channel, *key);
    m.mac_size = static_cast<std::int16_t>(mac.size());
    m.mac.assign(mac.begin(), mac.end());
  }
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  (void)m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

// ---- outcomes ------------------------------------------------------------------------------

namespace {
constexpr std::array<const char*, kBoundaryOutcomeCount> kOutcomeNames{
    "applied",       "undecodable",      "oversized",    "no_mac",
    "no_key",        "unknown_key",      "bad_mac",      "replay",
    "stale",         "before_start",     "sender_table_full", "bad_request",
    "bad_controller", "bad_flag",        "setpoint_not_finite", "setpoint_out_of_range",
    "rate_limited",  "queue_full",       "superseded",   "already_disarmed",
    "still_failsafe"};
}  // namespace

const char* to_string(CommandOutcome o) {
  const int slot = outcome_slot(o);
  if (slot < 0) return "unknown";
  if (slot < kBoundaryOutcomeCount) return kOutcomeNames[static_cast<std::size_t>(slot)];
  return lqdg::to_string(static_cast<Reason>(slot - kBoundaryOutcomeCount));
}

int outcome_slot(CommandOutcome o) {
  const int v = static_cast<int>(o);
  if (v >= 0 && v < kBoundaryOutcomeCount) return v;
  if (v >= 100 && v < 100 + kReasonCount) return kBoundaryOutcomeCount + (v - 100);
  return -1;
}

CommandOutcome outcome_of_slot(int slot) {
  return slot < kBoundaryOutcomeCount
             ? static_cast<CommandOutcome>(slot)
             : static_cast<CommandOutcome>(100 + slot - kBoundaryOutcomeCount);
}

bool accepted(CommandOutcome o) {
  return o == CommandOutcome::applied || o == CommandOutcome::already_disarmed ||
         o == CommandOutcome::still_failsafe || o == loop_outcome(Reason::arm_command) ||
         o == loop_outcome(Reason::disarm_command) || o == loop_outcome(Reason::reset_command);
}

bool unauthenticated_refusal(CommandOutcome o) {
  switch (o) {
    case CommandOutcome::undecodable:
    case CommandOutcome::oversized:
    case CommandOutcome::no_mac:
    case CommandOutcome::no_key:
    case CommandOutcome::unknown_key:
    case CommandOutcome::bad_mac:
    case CommandOutcome::rate_limited:
      return true;
    default:
      return false;
  }
}

const char* to_string(CommandKind k) {
  constexpr std::array<const char*, kCommandKindCount> names{"heartbeat", "setpoint", "controller",
                                                             "arm",       "disarm",   "reset"};
  const auto i = static_cast<std::size_t>(k);
  return i < names.size() ? names[i] : "unknown";
}

CommandKind kind_of(const CommandUpdate& u) {
  switch (u.request) {
    case Request::arm: return CommandKind::arm;
    case Request::disarm: return CommandKind::disarm;
    case Request::reset: return CommandKind::reset;
    case Request::none: break;
  }
  if (u.set_setpoint) return CommandKind::setpoint;
  if (u.set_controller) return CommandKind::controller;
  return CommandKind::heartbeat;
}

// ---- replay guard --------------------------------------------------------------------------

std::uint64_t ReplayGuard::last(std::uint32_t key_id, std::uint32_t sender) const {
  for (std::size_t i = 0; i < n_; ++i) {
    if (table_[i].key_id == key_id && table_[i].sender == sender) return table_[i].counter;
  }
  return 0;
}

bool ReplayGuard::accept(std::uint32_t key_id, std::uint32_t sender, std::uint64_t counter,
                         std::int64_t now_wall_us, std::int64_t keep_us) {
  for (std::size_t i = 0; i < n_; ++i) {
    Entry& e = table_[i];
    if (e.key_id == key_id && e.sender == sender) {
      e.counter = counter;
      e.last_wall_us = now_wall_us;
      return true;
    }
  }
  std::size_t slot = n_;
  if (n_ == kCapacity) {
    // The sender heard from longest ago, if that is long enough for its packets to be stale.
    std::size_t oldest = 0;
    for (std::size_t i = 1; i < n_; ++i) {
      if (table_[i].last_wall_us < table_[oldest].last_wall_us) oldest = i;
    }
    if (now_wall_us - table_[oldest].last_wall_us <= keep_us) return false;
    slot = oldest;
  } else {
    ++n_;
  }
  table_[slot] = Entry{key_id, sender, counter, now_wall_us};
  return true;
}

std::string ReplayGuard::to_text() const {
  std::string s =
      "# lqdg-fw: the last command counter accepted from each key and sender (docs/security.md).\n"
      "# Written by the firmware; deleting it lets commands captured earlier through until they\n"
      "# are older than commands.time_window_s.\n";
  s += kCountersTag;
  s += "\n";
  for (std::size_t i = 0; i < n_; ++i) {
    const Entry& e = table_[i];
    appendf(s, "%u %u %llu %lld\n", e.key_id, e.sender, static_cast<unsigned long long>(e.counter),
            static_cast<long long>(e.last_wall_us));
  }
  return s;
}

Result<void> ReplayGuard::from_text(std::string_view text, std::string_view name) {
  ReplayGuard g;
  bool header = false;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::string where = std::string(name) + ":" + std::to_string(line_no) + ": ";
    std::string_view w[4];
    const std::size_t n = words(line, w, 4);
    if (n == 0 || w[0][0] == '#') continue;
    if (!header) {
      if (n != 1 || w[0] != kCountersTag) {
        return error(where + "not a command counter file (expected the line " +
                     std::string(kCountersTag) + ")");
      }
      header = true;
      continue;
    }
    Entry e;
    if (n != 4 || !parse_uint(w[0], e.key_id) || !parse_uint(w[1], e.sender) ||
        !parse_uint(w[2], e.counter) || !parse_int64(w[3], e.last_wall_us)) {
      return error(where + "expected `<key_id> <sender> <counter> <last_wall_us>`, got " +
                   safe_quote(line));
    }
    if (g.last(e.key_id, e.sender) != 0) {
      return error(where + "key " + std::to_string(e.key_id) + " sender " +
                   std::to_string(e.sender) + " is listed twice");
    }
    if (g.n_ == kCapacity) {
      return error(where + "more than " + std::to_string(kCapacity) + " senders");
    }
    g.table_[g.n_++] = e;
  }
  if (!header) {
    return error(std::string(name) + ": not a command counter file (expected the line " +
                 std::string(kCountersTag) + ")");
  }
  *this = g;
  return ok();
}

// ---- the verifier --------------------------------------------------------------------------

CommandVerifier::CommandVerifier(VerifierSettings s) : s_(std::move(s)) { (void)crypto_init(); }

Verdict CommandVerifier::check(const void* data, std::size_t n, std::int64_t now_wall_us,
                               bool within_budget) {
  Verdict v;
  const auto refuse = [&v](CommandOutcome o, std::string detail) {
    v.outcome = o;
    if (detail.size() > 200) detail.resize(200);
    v.detail = std::move(detail);
    return v;
  };
  if (n > kMaxCommandBytes) {
    return refuse(CommandOutcome::oversized,
                  format("%zu bytes: a command is at most %zu", n, kMaxCommandBytes));
  }
  if (!decode_command(data, n, v.cmd)) {
    return refuse(CommandOutcome::undecodable,
                  format("%zu bytes that are not a command_t of this version", n));
  }
  v.decoded = true;
  const CommandFields& f = v.cmd.f;
  // The cheap refusals first (quick_refusal() finds the same ones without decoding); the rate
  // budget guards what costs: the MAC.
  const auto over_budget = [&] {
    return !within_budget && f.request != static_cast<std::int8_t>(Request::disarm);
  };
  if (s_.insecure && over_budget()) {
    return refuse(CommandOutcome::rate_limited, "more commands than commands.max_rate_hz allows");
  }
  if (!s_.insecure) {
    if (v.cmd.mac_size == 0) {
      return refuse(CommandOutcome::no_mac,
                    "the command carries no MAC (unauthenticated); sign it with the key "
                    "(lqdg-cmd --key-file)");
    }
    if (s_.keys.empty()) {
      return refuse(CommandOutcome::no_key,
                    "the firmware has no command key and accepts no command");
    }
    for (std::size_t i = 0; i < s_.keys.size(); ++i) {
      if (s_.keys[i].id == f.key_id) {
        v.key_known = true;
        v.key_index = i;
      }
    }
    if (!v.key_known) {
      return refuse(CommandOutcome::unknown_key,
                    format("key id %u is not one of the firmware's keys", f.key_id));
    }
    if (over_budget()) {
      return refuse(CommandOutcome::rate_limited,
                    "more commands than commands.max_rate_hz allows");
    }
    if (!command_mac_ok(f, s_.channel, s_.keys[v.key_index], v.cmd.mac.data(), v.cmd.mac_size)) {
      return refuse(CommandOutcome::bad_mac,
                    format("the MAC does not match key %u (forged, altered, or another key with "
                           "the same id)",
                           f.key_id));
    }
  }
  const std::uint64_t last = guard_.last(f.key_id, f.sender);
  if (f.counter == 0 || f.counter <= last) {
    return refuse(CommandOutcome::replay,
                  format("counter %llu of sender %u is not above the last accepted, %llu (a "
                         "copy of an earlier command)",
                         static_cast<unsigned long long>(f.counter), f.sender,
                         static_cast<unsigned long long>(last)));
  }
  const double skew_s = (static_cast<double>(f.utime) - static_cast<double>(now_wall_us)) * 1e-6;
  if (!(std::abs(skew_s) <= s_.time_window_s)) {
    return refuse(CommandOutcome::stale,
                  format("sent %.3g s %s the board's clock, outside commands.time_window_s = %g s "
                         "(a late copy, or a clock not synchronized: check NTP on both)",
                         std::abs(skew_s), skew_s < 0 ? "before" : "after", s_.time_window_s));
  }
  if (f.utime < s_.start_wall_us) {
    return refuse(CommandOutcome::before_start,
                  format("sent %.3g s before this firmware started",
                         static_cast<double>(s_.start_wall_us - f.utime) * 1e-6));
  }
  const auto keep_us = static_cast<std::int64_t>((2.0 * s_.time_window_s + 1.0) * 1e6);
  // Authenticated and fresh: the counter is spent whatever the fields say, so a copy of a
  // refused command is a replay too.
  if (!guard_.accept(f.key_id, f.sender, f.counter, now_wall_us, keep_us)) {
    return refuse(CommandOutcome::sender_table_full,
                  format("more than %zu senders within %.3g s", ReplayGuard::kCapacity,
                         static_cast<double>(keep_us) * 1e-6));
  }
  dirty_ = true;
  if (f.request < 0 || f.request >= kRequestCount) {
    return refuse(CommandOutcome::bad_request,
                  format("request %d is not 0 (none), 1 (arm), 2 (disarm) or 3 (reset)",
                         static_cast<int>(f.request)));
  }
  if (f.controller < -1 || f.controller >= kControllerKindCount) {
    return refuse(CommandOutcome::bad_controller,
                  format("controller %d is not -1 (keep), 0 (lqdg), 1 (lqir), 2 (lqr) or 3 (none)",
                         static_cast<int>(f.controller)));
  }
  if (f.set_setpoint > 1) {
    return refuse(CommandOutcome::bad_flag,
                  format("set_setpoint is %u, neither 0 nor 1", static_cast<unsigned>(f.set_setpoint)));
  }
  CommandUpdate& u = v.update;
  u.request = static_cast<Request>(f.request);
  u.set_controller = f.controller >= 0;
  if (u.set_controller) u.controller = static_cast<ControllerKind>(f.controller);
  u.set_setpoint = f.set_setpoint == 1;
  if (u.set_setpoint) {
    for (std::size_t a = 0; a < 3; ++a) {
      const double x = f.setpoint[a];
      if (!std::isfinite(x)) {
        return refuse(CommandOutcome::setpoint_not_finite,
                      format("the %s setpoint is %g", kAxisNames[a], x));
      }
      if (!(std::abs(x) <= s_.angle_limit_rad[a])) {
        return refuse(CommandOutcome::setpoint_out_of_range,
                      format("the %s setpoint %.6g deg is outside +-%.6g deg "
                             "(control.angle_limit_deg); it is refused, not clamped",
                             kAxisNames[a], x * kDegPerRad, s_.angle_limit_rad[a] * kDegPerRad));
      }
      u.setpoint[a] = x;
    }
  }
  v.outcome = CommandOutcome::applied;
  return v;
}

CommandOutcome CommandVerifier::quick_refusal(const void* data, std::size_t n) const {
  // command_t: the 8-byte type fingerprint, key_id (int32, big-endian) at 8, the fixed fields
  // to 59, mac_size (int16) at 59, the MAC from 61 (decode_command() has the same layout).
  constexpr std::size_t kKeyIdAt = 8, kMacSizeAt = 59, kFixed = 61;
  if (n > kMaxCommandBytes) return CommandOutcome::oversized;
  if (data == nullptr || n < kFixed) return CommandOutcome::undecodable;
  const auto* p = static_cast<const std::uint8_t*>(data);
  static const std::uint64_t fingerprint = static_cast<std::uint64_t>(lqdg_lcm::command_t::getHash());
  std::uint64_t fp = 0;
  for (std::size_t i = 0; i < 8; ++i) fp = (fp << 8) | p[i];
  const auto mac_size = static_cast<std::int16_t>((p[kMacSizeAt] << 8) | p[kMacSizeAt + 1]);
  if (fp != fingerprint || mac_size < 0 || static_cast<std::size_t>(mac_size) > kCommandMacBytes ||
      n != kFixed + static_cast<std::size_t>(mac_size)) {
    return CommandOutcome::undecodable;
  }
  if (s_.insecure) return CommandOutcome::applied;
  if (mac_size == 0) return CommandOutcome::no_mac;
  if (s_.keys.empty()) return CommandOutcome::no_key;
  const std::uint32_t key_id = (std::uint32_t{p[kKeyIdAt]} << 24) | (std::uint32_t{p[kKeyIdAt + 1]} << 16) |
                               (std::uint32_t{p[kKeyIdAt + 2]} << 8) | std::uint32_t{p[kKeyIdAt + 3]};
  for (const CommandKey& k : s_.keys) {
    if (k.id == key_id) return CommandOutcome::applied;
  }
  return CommandOutcome::unknown_key;
}

// ---- answers -------------------------------------------------------------------------------

std::vector<std::uint8_t> ack_mac_input(const AckFields& a, std::string_view channel) {
  std::vector<std::uint8_t> b;
  put_bytes(b, kAckDomain);
  put_channel(b, channel);
  put_be(b, a.key_id, 4);
  put_be(b, a.sender, 4);
  put_be(b, a.counter, 8);
  put_be(b, static_cast<std::uint64_t>(a.t_us), 8);
  put_u8(b, a.accepted ? 1 : 0);
  put_be(b, static_cast<std::uint16_t>(a.reason), 2);
  put_u8(b, static_cast<std::uint8_t>(a.state));
  for (const std::string* s : {&a.reason_name, &a.detail}) {
    const std::size_t len = std::min<std::size_t>(s->size(), 0xffff);
    put_be(b, len, 2);
    put_bytes(b, std::string_view(*s).substr(0, len));
  }
  return b;
}

std::array<std::uint8_t, kCommandMacBytes> ack_mac(const AckFields& a, std::string_view channel,
                                                   const CommandKey& key) {
  return mac_of(ack_mac_input(a, channel), key);
}

bool ack_mac_ok(const AckFields& a, std::string_view channel, const CommandKey& key,
                const std::uint8_t* mac, std::size_t n) {
  return n == kCommandMacBytes && mac_matches(ack_mac_input(a, channel), key, mac, n);
}

bool decode_ack(const void* data, std::size_t n, WireAck& out) {
  // Checked before the generated decoder runs: it trusts a string's length (a negative or zero
  // one makes std::string::assign read far out of the buffer) and mac_size (see
  // decode_command). Layout: 8-byte fingerprint, t_us, key_id, sender, counter, accepted,
  // reason (35 bytes so far), reason_name and detail (int32 length with the NUL, bytes),
  // state, mac_size, MAC.
  if (data == nullptr || n > kMaxAckBytes || n < 35) return false;
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::size_t at = 35;
  for (int i = 0; i < 2; ++i) {
    if (n - at < 4) return false;
    const std::int32_t len = static_cast<std::int32_t>(
        (std::uint32_t{p[at]} << 24) | (std::uint32_t{p[at + 1]} << 16) |
        (std::uint32_t{p[at + 2]} << 8) | std::uint32_t{p[at + 3]});
    at += 4;
    if (len < 1 || static_cast<std::size_t>(len) > n - at) return false;
    if (p[at + static_cast<std::size_t>(len) - 1] != 0) return false;  // the terminating NUL
    at += static_cast<std::size_t>(len);
  }
  if (n - at < 3) return false;
  const auto mac_size = static_cast<std::int16_t>((p[at + 1] << 8) | p[at + 2]);
  if (mac_size < 0 || static_cast<std::size_t>(mac_size) > kCommandMacBytes) return false;
  lqdg_lcm::command_ack_t m{};
  const int used = m.decode(data, 0, static_cast<int>(n));
  if (used < 0 || static_cast<std::size_t>(used) != n) return false;
  out = WireAck{};
  out.a.t_us = m.t_us;
  out.a.key_id = static_cast<std::uint32_t>(m.key_id);
  out.a.sender = static_cast<std::uint32_t>(m.sender);
  out.a.counter = static_cast<std::uint64_t>(m.counter);
  out.a.accepted = m.accepted != 0;
  out.a.reason = m.reason;
  out.a.state = m.state;
  out.a.reason_name = m.reason_name;
  out.a.detail = m.detail;
  out.mac_size = static_cast<std::uint16_t>(m.mac_size);
  for (std::size_t i = 0; i < out.mac_size; ++i) out.mac[i] = static_cast<std::uint8_t>(m.mac[i]);
  return true;
}

std::vector<std::uint8_t> encode_ack(const AckFields& a, std::string_view channel,
                                     const CommandKey* key) {
  lqdg_lcm::command_ack_t m{};
  m.t_us = a.t_us;
  m.key_id = static_cast<std::int32_t>(a.key_id);
  m.sender = static_cast<std::int32_t>(a.sender);
  m.counter = static_cast<std::int64_t>(a.counter);
  m.accepted = a.accepted ? 1 : 0;
  m.reason = a.reason;
  m.state = a.state;
  // LCM strings end at the first NUL: none may be inside (the MAC covers the text as sent).
  m.reason_name = a.reason_name.substr(0, a.reason_name.find('\0'));
  m.detail = a.detail.substr(0, a.detail.find('\0'));
  if (key != nullptr) {
    AckFields signed_fields = a;
    signed_fields.reason_name = m.reason_name;
    signed_fields.detail = m.detail;
    const auto mac = ack_mac(signed_fields, channel, *key);
    m.mac_size = static_cast<std::int16_t>(mac.size());
    m.mac.assign(mac.begin(), mac.end());
  }
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  (void)m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

std::string safe_quote(std::string_view text, std::size_t max_bytes) {
  std::string s = "'";
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (s.size() >= max_bytes + 1) {
      s += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\'' && c != '\\') {
      s += static_cast<char>(c);
    } else {
      appendf(s, "\\x%02x", c);
    }
  }
  s += "'";
  return s;
}

}  // namespace lqdg::host
