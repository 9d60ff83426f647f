// Authentication of operator commands (src/command_auth.cpp): key files, the canonical bytes and
// the MAC against an independent implementation (tools/python/make_command_vectors.py: Python's
// struct, hmac, hashlib, and LCM's fingerprint algorithm), the replay guard and its state file
// across a restart, and every refusal of the verifier.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lqdg/base/units.hpp"
#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/lcm_url.hpp"
#include "support/test_data.hpp"

namespace lqdg::host {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<std::uint8_t> from_hex(const std::string& h) {
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) {
    b.push_back(static_cast<std::uint8_t>(std::stoul(h.substr(i, 2), nullptr, 16)));
  }
  return b;
}
std::string to_hex(const std::uint8_t* p, std::size_t n) {
  std::string s;
  char buf[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", p[i]);
    s += buf;
  }
  return s;
}
double from_bits(std::uint64_t u) {
  double d = 0;
  std::memcpy(&d, &u, sizeof d);
  return d;
}

const json& vectors() {
  static const json j = lqdg::test::test_data_json("command_vectors.json");
  return j;
}

CommandKey reference_key() {
  CommandKey k;
  k.id = vectors()["key_id"].get<std::uint32_t>();
  const auto b = from_hex(vectors()["key_hex"].get<std::string>());
  std::copy(b.begin(), b.end(), k.secret.begin());
  return k;
}

CommandFields fields_of(const json& f) {
  CommandFields c;
  c.key_id = f["key_id"].get<std::uint32_t>();
  c.sender = f["sender"].get<std::uint32_t>();
  c.counter = f["counter"].get<std::uint64_t>();
  c.utime = f["utime"].get<std::int64_t>();
  c.request = static_cast<std::int8_t>(f["request"].get<int>());
  c.controller = static_cast<std::int8_t>(f["controller"].get<int>());
  c.set_setpoint = static_cast<std::uint8_t>(f["set_setpoint"].get<int>());
  for (std::size_t i = 0; i < 3; ++i) c.setpoint[i] = from_bits(f["setpoint_bits"][i].get<std::uint64_t>());
  return c;
}

/// A scratch directory, removed at the end.
struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/lqdg-auth-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

void write_file(const fs::path& p, const std::string& text, mode_t mode) {
  std::ofstream(p) << text;
  ::chmod(p.c_str(), mode);
}

// ---- the wire against the independent reference --------------------------------------------

TEST(CommandWire, CanonicalBytesMacAndDatagramMatchTheReference) {
  const CommandKey key = reference_key();
  int n = 0;
  for (const json& c : vectors()["commands"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const CommandFields f = fields_of(c["fields"]);
    const auto in = command_mac_input(f, c["fields"]["channel"].get<std::string>());
    EXPECT_EQ(to_hex(in.data(), in.size()), c["mac_input_hex"].get<std::string>());
    const auto mac = command_mac(f, "LQDG_COMMAND", key);
    EXPECT_EQ(to_hex(mac.data(), mac.size()), c["mac_hex"].get<std::string>());
    const auto dgram = encode_command(f, "LQDG_COMMAND", &key);
    EXPECT_EQ(to_hex(dgram.data(), dgram.size()), c["datagram_hex"].get<std::string>());
    const auto unsigned_dgram = encode_command(f, "LQDG_COMMAND", nullptr);
    EXPECT_EQ(to_hex(unsigned_dgram.data(), unsigned_dgram.size()),
              c["unsigned_datagram_hex"].get<std::string>());
    // And back.
    const auto ref = from_hex(c["datagram_hex"].get<std::string>());
    WireCommand w;
    ASSERT_TRUE(decode_command(ref.data(), ref.size(), w));
    EXPECT_EQ(w.f.counter, f.counter);
    EXPECT_EQ(w.mac_size, kCommandMacBytes);
    EXPECT_TRUE(command_mac_ok(w.f, "LQDG_COMMAND", key, w.mac.data(), w.mac_size));
    ++n;
  }
  EXPECT_EQ(n, 9);
}

TEST(CommandWire, AnswersMatchTheReference) {
  const CommandKey key = reference_key();
  for (const json& a : vectors()["acks"]) {
    const json& f = a["fields"];
    AckFields x;
    x.t_us = f["t_us"].get<std::int64_t>();
    x.key_id = f["key_id"].get<std::uint32_t>();
    x.sender = f["sender"].get<std::uint32_t>();
    x.counter = f["counter"].get<std::uint64_t>();
    x.accepted = f["accepted"].get<bool>();
    x.reason = static_cast<std::int16_t>(f["reason"].get<int>());
    x.state = static_cast<std::int8_t>(f["state"].get<int>());
    x.reason_name = f["reason_name"].get<std::string>();
    x.detail = f["detail"].get<std::string>();
    const auto in = ack_mac_input(x, "LQDG_COMMAND_ACK");
    EXPECT_EQ(to_hex(in.data(), in.size()), a["mac_input_hex"].get<std::string>());
    const auto mac = ack_mac(x, "LQDG_COMMAND_ACK", key);
    EXPECT_EQ(to_hex(mac.data(), mac.size()), a["mac_hex"].get<std::string>());
    const auto dgram = encode_ack(x, "LQDG_COMMAND_ACK", &key);
    EXPECT_EQ(to_hex(dgram.data(), dgram.size()), a["datagram_hex"].get<std::string>());
    WireAck w;
    ASSERT_TRUE(decode_ack(dgram.data(), dgram.size(), w));
    EXPECT_EQ(w.a.detail, x.detail);
    EXPECT_TRUE(ack_mac_ok(w.a, "LQDG_COMMAND_ACK", key, w.mac.data(), w.mac_size));
    w.a.accepted = !w.a.accepted;  // a flipped verdict no longer verifies
    EXPECT_FALSE(ack_mac_ok(w.a, "LQDG_COMMAND_ACK", key, w.mac.data(), w.mac_size));
  }
}

TEST(CommandWire, EveryFieldIsCoveredByTheMac) {
  const CommandKey key = reference_key();
  const CommandFields base = fields_of(vectors()["commands"][4]["fields"]);
  const auto mac = command_mac(base, "LQDG_COMMAND", key);
  ASSERT_TRUE(command_mac_ok(base, "LQDG_COMMAND", key, mac.data(), mac.size()));
  std::vector<CommandFields> changed(10, base);
  changed[0].key_id ^= 1;
  changed[1].sender ^= 1;
  changed[2].counter ^= 1;
  changed[3].utime ^= 1;
  changed[4].request = 1;
  changed[5].controller = 0;
  changed[6].set_setpoint = 0;
  changed[7].setpoint[0] = std::nextafter(base.setpoint[0], 1.0);
  changed[8].setpoint[1] = -base.setpoint[1];
  changed[9].setpoint[2] = 0.0;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    EXPECT_FALSE(command_mac_ok(changed[i], "LQDG_COMMAND", key, mac.data(), mac.size())) << i;
  }
  EXPECT_FALSE(command_mac_ok(base, "OTHER_COMMAND", key, mac.data(), mac.size()));
  CommandKey other = key;
  other.secret[31] ^= 0x80;
  EXPECT_FALSE(command_mac_ok(base, "LQDG_COMMAND", other, mac.data(), mac.size()));
  EXPECT_FALSE(command_mac_ok(base, "LQDG_COMMAND", key, mac.data(), 31));
}

TEST(CommandWire, DecoderRefusesWhatIsNotACommand) {
  const auto good = from_hex(vectors()["commands"][1]["datagram_hex"].get<std::string>());
  WireCommand w;
  ASSERT_TRUE(decode_command(good.data(), good.size(), w));
  for (std::size_t n = 0; n < good.size(); ++n) {
    EXPECT_FALSE(decode_command(good.data(), n, w)) << "truncated to " << n;
  }
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_FALSE(decode_command(longer.data(), longer.size(), w)) << "a trailing byte";
  std::vector<std::uint8_t> other_type = good;
  other_type[0] ^= 1;
  EXPECT_FALSE(decode_command(other_type.data(), other_type.size(), w)) << "another fingerprint";
  std::vector<std::uint8_t> negative = good;
  negative[59] = 0xff;  // mac_size -1 (the generated decoder would resize to 2^64 - 1)
  negative[60] = 0xff;
  EXPECT_FALSE(decode_command(negative.data(), negative.size(), w));
  std::vector<std::uint8_t> big = good;
  big[60] = 33;  // more MAC than a MAC
  EXPECT_FALSE(decode_command(big.data(), big.size(), w));
  EXPECT_FALSE(decode_command(nullptr, 0, w));
}

TEST(CommandWire, AnswerDecoderChecksTheLengthsTheGeneratedCodeTrusts) {
  const auto good = from_hex(vectors()["acks"][1]["datagram_hex"].get<std::string>());
  WireAck w;
  ASSERT_TRUE(decode_ack(good.data(), good.size(), w));
  EXPECT_EQ(w.a.reason_name, "setpoint_out_of_range");
  for (std::size_t n = 0; n < good.size(); ++n) EXPECT_FALSE(decode_ack(good.data(), n, w)) << n;
  // reason_name's int32 length at offset 35: zero, negative, past the end, no NUL.
  for (const std::uint32_t len : {0U, 0xffffffffU, 0x80000000U, 1000U, 3U}) {
    std::vector<std::uint8_t> b = good;
    b[35] = static_cast<std::uint8_t>(len >> 24);
    b[36] = static_cast<std::uint8_t>(len >> 16);
    b[37] = static_cast<std::uint8_t>(len >> 8);
    b[38] = static_cast<std::uint8_t>(len);
    EXPECT_FALSE(decode_ack(b.data(), b.size(), w)) << len;
  }
}

// ---- keys ----------------------------------------------------------------------------------

TEST(KeyFile, RoundTripAndRefusals) {
  const CommandKey a = generate_key(), b = generate_key(42);
  EXPECT_GE(a.id, 1U);
  EXPECT_LE(a.id, 0x7fffffffU);
  EXPECT_EQ(b.id, 42U);
  EXPECT_NE(a.secret, b.secret);
  const std::string text = key_file_text({a, b});
  const auto keys = parse_key_file(text, "k");
  ASSERT_TRUE(keys) << keys.message();
  ASSERT_EQ(keys->size(), 2U);
  EXPECT_EQ((*keys)[0].secret, a.secret);
  EXPECT_EQ((*keys)[1].id, 42U);

  const std::string hex(64, 'a');
  const struct {
    std::string text, expect;
  } bad[] = {
      {"", "holds no key"},
      {"# only a comment\n\n", "holds no key"},
      {"lqdg-command-key-v2 1 " + hex + "\n", "k:1: not a key line"},
      {"lqdg-command-key-v1 0 " + hex + "\n", "key id '0'"},
      {"lqdg-command-key-v1 2147483648 " + hex + "\n", "key id '2147483648'"},
      {"lqdg-command-key-v1 -5 " + hex + "\n", "key id '-5'"},
      {"lqdg-command-key-v1 5 " + hex + "\nlqdg-command-key-v1 5 " + hex + "\n",
       "k:2: key id 5 is given twice"},
      {"lqdg-command-key-v1 5 " + hex.substr(1) + "\n", "64 hex digits"},
      {"lqdg-command-key-v1 5 " + hex.substr(2) + "zz\n", "64 hex digits"},
      {"lqdg-command-key-v1 5 " + hex + " extra\n", "not a key line"},
  };
  for (const auto& c : bad) {
    const auto r = parse_key_file(c.text, "k");
    ASSERT_FALSE(r) << c.text;
    EXPECT_NE(r.message().find(c.expect), std::string::npos) << r.message();
  }
  std::string many;
  for (int i = 1; i <= 17; ++i) many += "lqdg-command-key-v1 " + std::to_string(i) + " " + hex + "\n";
  EXPECT_NE(parse_key_file(many, "k").message().find("more than 16 keys"), std::string::npos);
}

TEST(KeyFile, PermissionsOpenToOthersAreRefused) {
  TempDir d;
  const fs::path p = d.path / "command.key";
  const std::string text = key_file_text({generate_key(3)});
  for (const mode_t ok : {0600, 0640, 0400, 0440}) {
    write_file(p, text, ok);
    const auto r = load_key_file(p.string());
    EXPECT_TRUE(r) << std::oct << ok << ": " << r.message();
  }
  for (const mode_t bad : {0644, 0604, 0660, 0666, 0602}) {
    write_file(p, text, bad);
    const auto r = load_key_file(p.string());
    ASSERT_FALSE(r) << std::oct << bad;
    EXPECT_NE(r.message().find("chmod 640"), std::string::npos) << r.message();
  }
  EXPECT_FALSE(load_key_file((d.path / "none").string()));
  EXPECT_FALSE(load_key_file(d.path.string())) << "a directory";
}

// Every kind of bad key file the reader can be given (issue 15: files), each refused with the
// file's name and the reason, never a crash, never a key made of what was there.
TEST(KeyFileHostile, EveryBadFileIsRefusedWithItsNameAndTheReason) {
  TempDir d;
  const std::string hex(64, 'a');
  const std::string good = "lqdg-command-key-v1 5 " + hex + "\n";
  const auto refused = [](const fs::path& p, const std::string& expect) {
    const auto r = load_key_file(p.string());
    ASSERT_FALSE(r) << p;
    EXPECT_NE(r.message().find(p.string()), std::string::npos) << r.message();
    EXPECT_NE(r.message().find(expect), std::string::npos) << expect << " in: " << r.message();
    EXPECT_LE(r.message().size(), 600U) << "a bounded message";
  };
  // Not a regular file.
  refused(d.path, "directory");
  const fs::path fifo = d.path / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  refused(fifo, "FIFO");  // refused at once: no writer is waited for
  refused("/dev/null", "device");
  refused("/dev/zero", "device");
  const fs::path link = d.path / "link-to-zero";
  fs::create_symlink("/dev/zero", link);
  refused(link, "device");
  refused(d.path / "missing", "no such file");
  // Empty, oversized (before reading), a key line buried after 16 KiB of comments.
  write_file(d.path / "empty", "", 0600);
  refused(d.path / "empty", "empty");
  write_file(d.path / "big", std::string(kMaxKeyFileBytes, '#') + "\n" + good, 0600);
  refused(d.path / "big", "more than the limit of 16 KiB");
  // What is inside: each line's problem, with the line number.
  const struct {
    std::string name, text, expect;
  } bad[] = {
      {"only-comments", "# a key file\n\n   \n", "holds no key"},
      {"truncated-secret", "lqdg-command-key-v1 5 " + hex.substr(0, 63) + "\n", ":1: the secret is not 64 hex"},
      {"half-secret", "lqdg-command-key-v1 5 " + hex.substr(0, 32) + "\n", "64 hex digits"},
      {"long-secret", "lqdg-command-key-v1 5 " + hex + "a\n", "64 hex digits"},
      {"double-secret", "lqdg-command-key-v1 5 " + hex + hex + "\n", "64 hex digits"},
      {"non-hex", "lqdg-command-key-v1 5 " + hex.substr(0, 62) + "g0\n", "64 hex digits"},
      {"utf8-in-secret", "lqdg-command-key-v1 5 " + hex.substr(0, 62) + "\xc3\xa9\n", "64 hex digits"},
      {"nul-in-secret", "lqdg-command-key-v1 5 " + hex.substr(0, 31) + std::string(1, '\0') + hex.substr(0, 32) + "\n", "64 hex digits"},
      {"zero-secret", "lqdg-command-key-v1 5 " + std::string(64, '0') + "\n", "all zeros"},
      {"bom", "\xef\xbb\xbf" + good, ":1: not a key line"},
      {"utf16", std::string("l\0q\0d\0g\0", 8) + "\n", ":1: not a key line"},
      {"binary", std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10) + "\n", "not a key line"},
      {"trailing-word", "lqdg-command-key-v1 5 " + hex + " # mine\n", "not a key line"},
      {"trailing-garbage-line", good + "garbage\n", ":2: not a key line"},
      {"missing-secret", "lqdg-command-key-v1 5\n", "not a key line"},
      {"other-version", "lqdg-command-key-v2 5 " + hex + "\n", "not a key line"},
      {"id-zero", "lqdg-command-key-v1 0 " + hex + "\n", "key id '0'"},
      {"id-leading-zero", "lqdg-command-key-v1 010 " + hex + "\n", "key id '010'"},
      {"id-plus", "lqdg-command-key-v1 +5 " + hex + "\n", "key id '+5'"},
      {"id-negative", "lqdg-command-key-v1 -5 " + hex + "\n", "key id '-5'"},
      {"id-hex", "lqdg-command-key-v1 0x10 " + hex + "\n", "key id '0x10'"},
      {"id-float", "lqdg-command-key-v1 5.0 " + hex + "\n", "key id '5.0'"},
      {"id-exponent", "lqdg-command-key-v1 1e3 " + hex + "\n", "key id '1e3'"},
      {"id-2^31", "lqdg-command-key-v1 2147483648 " + hex + "\n", "key id '2147483648'"},
      {"id-huge", "lqdg-command-key-v1 " + std::string(30, '9') + " " + hex + "\n", "is not an integer"},
      {"id-arabic-digit", "lqdg-command-key-v1 \xd9\xa5 " + hex + "\n", "key id '\\xd9\\xa5'"},
      {"id-twice", good + good, ":2: key id 5 is given twice"},
  };
  for (const auto& c : bad) {
    SCOPED_TRACE(c.name);
    const fs::path p = d.path / c.name;
    write_file(p, c.text, 0600);
    refused(p, c.expect);
  }
  // Accepted as keygen writes them, and with Windows line ends, tabs and no final newline.
  for (const std::string& text :
       {good, "lqdg-command-key-v1\t5\t" + hex + "\r\n", "# k\r\n" + good.substr(0, good.size() - 1),
        "lqdg-command-key-v1 5 " + std::string(64, 'A') + "\n"}) {
    write_file(d.path / "ok", text, 0600);
    const auto r = load_key_file((d.path / "ok").string());
    ASSERT_TRUE(r) << r.message();
    EXPECT_EQ((*r)[0].id, 5U);
  }
}

// The modes and owners a key file may have: like ssh, nothing for others; unlike ssh's own key,
// the board's is readable by the firmware's group (0640 root:lqdg, as the postinst makes it),
// never writable by it.
TEST(KeyFileHostile, ModesAndOwnersLikeSshButTheFirmwaresGroupMayRead) {
  TempDir d;
  const fs::path p = d.path / "command.key";
  const std::string text = key_file_text({generate_key(3)});
  for (const mode_t ok : {0600, 0640, 0400, 0440, 0700, 0740}) {
    write_file(p, text, ok);
    EXPECT_TRUE(load_key_file(p.string())) << std::oct << ok;
  }
  for (const mode_t bad : {0601, 0602, 0604, 0620, 0644, 0660, 0666, 0670, 0604, 0777}) {
    write_file(p, text, bad);
    const auto r = load_key_file(p.string());
    ASSERT_FALSE(r) << std::oct << bad;
    EXPECT_NE(r.message().find((bad & 07) != 0 ? "open to others" : "writable by its group"),
              std::string::npos)
        << r.message();
  }
  if (::geteuid() != 0) GTEST_SKIP() << "the owner checks need root (chown)";
  write_file(p, text, 0640);
  ASSERT_EQ(::chown(p.c_str(), 0, 65534), 0);
  EXPECT_TRUE(load_key_file(p.string())) << "root:<group> 0640, as the postinst makes it";
  ASSERT_EQ(::chown(p.c_str(), 65534, 65534), 0);
  const auto r = load_key_file(p.string());
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("belongs to user 65534"), std::string::npos) << r.message();
}

// keygen --force replaces a key file and nothing else.
TEST(KeyFileHostile, KeygenForceReplacesOnlyARegularFile) {
  TempDir d;
  KeygenOptions o;
  o.force = true;
  const fs::path fifo = d.path / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const fs::path link = d.path / "link";
  fs::create_symlink(d.path / "elsewhere", link);
  for (const auto& [path, what] : {std::pair<fs::path, std::string>{d.path, "a directory"},
                                   {fifo, "a FIFO"}, {link, "a symbolic link"}}) {
    o.path = path.string();
    const auto r = keygen(o);
    ASSERT_FALSE(r) << path;
    EXPECT_NE(r.message().find(what), std::string::npos) << r.message();
  }
  EXPECT_TRUE(fs::is_fifo(fifo)) << "left as it was";
  EXPECT_FALSE(fs::exists(d.path / "elsewhere")) << "nothing written through the link";
  o.path = "/dev/null";
  const auto r = keygen(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("a device"), std::string::npos) << r.message();
  o.force = false;
  o.if_missing = true;
  o.path = fifo.string();
  EXPECT_FALSE(keygen(o)) << "--if-missing: an existing FIFO is not a key to keep";
}

TEST(Keygen, WritesAPrivateFileAndNeverOverwritesOne) {
  TempDir d;
  KeygenOptions o;
  o.path = (d.path / "sub" / "command.key").string();
  const auto r = keygen(o);
  ASSERT_TRUE(r) << r.message();
  EXPECT_TRUE(r->created);
  struct stat st {};
  ASSERT_EQ(::stat(o.path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600U);
  const auto keys = load_key_file(o.path);
  ASSERT_TRUE(keys) << keys.message();
  ASSERT_EQ(r->ids.size(), 1U);
  EXPECT_EQ((*keys)[0].id, r->ids[0]);

  const auto again = keygen(o);
  ASSERT_FALSE(again);
  EXPECT_NE(again.message().find("never overwrites"), std::string::npos) << again.message();
  o.if_missing = true;
  const auto kept = keygen(o);
  ASSERT_TRUE(kept) << kept.message();
  EXPECT_FALSE(kept->created);
  EXPECT_EQ(kept->ids, r->ids);
  EXPECT_EQ((*load_key_file(o.path))[0].secret, (*keys)[0].secret) << "left as it was";
  o.if_missing = false;
  o.force = true;
  o.mode = 0640;
  o.key_id = 99;
  const auto replaced = keygen(o);
  ASSERT_TRUE(replaced) << replaced.message();
  EXPECT_EQ(replaced->ids, std::vector<std::uint32_t>{99});
  ASSERT_EQ(::stat(o.path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640U);
  EXPECT_NE((*load_key_file(o.path))[0].secret, (*keys)[0].secret);
  for (const unsigned m : {0644U, 0660U, 0400U}) {
    o.mode = m;
    EXPECT_FALSE(keygen(o)) << std::oct << m;
  }
  // No half-written file is left behind by any of it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(d.path / "sub")) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

// ---- the replay guard ----------------------------------------------------------------------

TEST(ReplayGuard, CountersPerSenderTextRoundTripAndEviction) {
  ReplayGuard g;
  EXPECT_EQ(g.last(1, 2), 0U);
  EXPECT_TRUE(g.accept(1, 2, 100, 5'000'000, 1'000'000));
  EXPECT_TRUE(g.accept(1, 3, 7, 5'000'000, 1'000'000));
  EXPECT_TRUE(g.accept(1, 2, 101, 5'100'000, 1'000'000));
  EXPECT_EQ(g.last(1, 2), 101U);
  EXPECT_EQ(g.last(1, 3), 7U);
  EXPECT_EQ(g.last(2, 2), 0U) << "another key, another sender";
  ReplayGuard h;
  ASSERT_TRUE(h.from_text(g.to_text(), "c"));
  EXPECT_EQ(h.size(), 2U);
  EXPECT_EQ(h.last(1, 2), 101U);

  // Full of senders heard from within keep_us: a new one is refused; later the oldest goes.
  ReplayGuard full;
  for (std::uint32_t s = 1; s <= ReplayGuard::kCapacity; ++s) {
    ASSERT_TRUE(full.accept(1, s, 1, 1'000'000 + s, 10'000'000));
  }
  EXPECT_FALSE(full.accept(1, 999, 1, 2'000'000, 10'000'000));
  EXPECT_TRUE(full.accept(1, 999, 1, 20'000'000, 10'000'000));
  EXPECT_EQ(full.last(1, 1), 0U) << "the oldest was evicted";
  EXPECT_EQ(full.last(1, 2), 1U);

  for (const char* bad :
       {"", "# nothing\n", "lqdg-command-counters-v2\n", "lqdg-command-counters-v1\n1 2 3\n",
        "lqdg-command-counters-v1\n1 2 x 4\n", "lqdg-command-counters-v1\n1 2 3 4\n1 2 5 6\n",
        "lqdg-command-counters-v1\n-1 2 3 4\n"}) {
    ReplayGuard r;
    EXPECT_FALSE(r.from_text(bad, "c")) << bad;
  }
}

// ---- the verifier --------------------------------------------------------------------------

constexpr std::int64_t kNow = 1'700'000'000'000'000;

struct Signer {
  CommandKey key = generate_key(11);
  std::uint32_t sender = 5;
  std::uint64_t counter = 1000;
  std::vector<std::uint8_t> make(CommandFields f, std::int64_t utime = kNow, bool sign = true) {
    f.key_id = key.id;
    f.sender = sender;
    f.counter = ++counter;
    f.utime = utime;
    return encode_command(f, "LQDG_COMMAND", sign ? &key : nullptr);
  }
};

VerifierSettings settings_for(const Signer& s) {
  VerifierSettings v;
  v.keys = {generate_key(12), s.key};
  v.time_window_s = 2.0;
  v.angle_limit_rad = {30 * kRadPerDeg, 30 * kRadPerDeg, 180 * kRadPerDeg};
  v.start_wall_us = kNow - 60'000'000;
  return v;
}

Verdict check(CommandVerifier& v, const std::vector<std::uint8_t>& b, std::int64_t now) {
  return v.check(b.data(), b.size(), now);
}

CommandFields setpoint(double roll_rad) {
  CommandFields f;
  f.set_setpoint = 1;
  f.setpoint = {roll_rad, 0.0, 0.0};
  return f;
}

TEST(CommandVerifier, AcceptsTheOperatorsCommands) {
  Signer s;
  CommandVerifier v(settings_for(s));
  CommandFields arm;
  arm.request = 1;
  Verdict r = check(v, s.make(arm), kNow);
  ASSERT_TRUE(r.ok()) << r.detail;
  EXPECT_EQ(r.update.request, Request::arm);
  EXPECT_TRUE(r.key_known);
  EXPECT_EQ(r.key_index, 1U);
  const auto sp = s.make(setpoint(30 * kRadPerDeg));  // exactly the limit: accepted
  r = v.check(sp.data(), sp.size(), kNow + 1'900'000);
  ASSERT_TRUE(r.ok()) << r.detail;
  EXPECT_TRUE(r.update.set_setpoint);
  EXPECT_DOUBLE_EQ(r.update.setpoint[0], 30 * kRadPerDeg);
  CommandFields ctl;
  ctl.controller = 2;
  const auto c = s.make(ctl, kNow - 1'999'999);
  r = v.check(c.data(), c.size(), kNow);
  ASSERT_TRUE(r.ok()) << r.detail;
  EXPECT_TRUE(r.update.set_controller);
  EXPECT_EQ(r.update.controller, ControllerKind::lqr);
  EXPECT_EQ(kind_of(r.update), CommandKind::controller);
  EXPECT_TRUE(v.take_dirty());
  EXPECT_FALSE(v.take_dirty());
}

/// The outcome of checking `bytes` with a fresh verifier for `s`.
CommandOutcome outcome(Signer& s, const std::vector<std::uint8_t>& bytes, std::int64_t now = kNow,
                       bool budget = true) {
  CommandVerifier v(settings_for(s));
  const Verdict r = v.check(bytes.data(), bytes.size(), now, budget);
  EXPECT_FALSE(r.detail.size() > 200);
  return r.outcome;
}

TEST(CommandVerifier, RefusesEachKindOfBadCommandWithItsReason) {
  Signer s;
  const CommandFields heartbeat;
  EXPECT_EQ(outcome(s, std::vector<std::uint8_t>(129, 0)), CommandOutcome::oversized);
  EXPECT_EQ(outcome(s, std::vector<std::uint8_t>(50, 7)), CommandOutcome::undecodable);
  EXPECT_EQ(outcome(s, s.make(heartbeat, kNow, false)), CommandOutcome::no_mac);
  // A forger who knows the key id but not the key.
  Signer forger;
  forger.key.id = s.key.id;
  EXPECT_EQ(outcome(s, forger.make(heartbeat)), CommandOutcome::bad_mac);
  Signer stranger;  // a key id the firmware does not have
  stranger.key.id = 77;
  EXPECT_EQ(outcome(s, stranger.make(heartbeat)), CommandOutcome::unknown_key);
  // Altered on the way: one bit of the setpoint.
  auto altered = s.make(setpoint(0.1));
  altered[40] ^= 0x01;
  EXPECT_EQ(outcome(s, altered), CommandOutcome::bad_mac);
  // The time window, both ways, and before the firmware started.
  EXPECT_EQ(outcome(s, s.make(heartbeat, kNow - 2'000'001)), CommandOutcome::stale);
  EXPECT_EQ(outcome(s, s.make(heartbeat, kNow + 2'000'001)), CommandOutcome::stale);
  EXPECT_EQ(outcome(s, s.make(heartbeat, kNow - 86'400'000'000)), CommandOutcome::stale);
  {
    VerifierSettings st = settings_for(s);
    st.start_wall_us = kNow - 1'000'000;
    CommandVerifier v(st);
    const auto old = s.make(heartbeat, kNow - 1'500'000);
    EXPECT_EQ(v.check(old.data(), old.size(), kNow).outcome, CommandOutcome::before_start);
  }
  // Fields: authenticated, but not a command the firmware can obey.
  CommandFields f;
  f.request = 4;
  EXPECT_EQ(outcome(s, s.make(f)), CommandOutcome::bad_request);
  f.request = -1;
  EXPECT_EQ(outcome(s, s.make(f)), CommandOutcome::bad_request);
  f = CommandFields{};
  f.controller = 7;  // the reference "controller_7": an unknown controller
  EXPECT_EQ(outcome(s, s.make(f)), CommandOutcome::bad_controller);
  f.controller = -2;
  EXPECT_EQ(outcome(s, s.make(f)), CommandOutcome::bad_controller);
  f = setpoint(0.1);
  f.set_setpoint = 2;
  EXPECT_EQ(outcome(s, s.make(f)), CommandOutcome::bad_flag);
  EXPECT_EQ(outcome(s, s.make(setpoint(std::numeric_limits<double>::quiet_NaN()))),
            CommandOutcome::setpoint_not_finite);
  EXPECT_EQ(outcome(s, s.make(setpoint(-std::numeric_limits<double>::infinity()))),
            CommandOutcome::setpoint_not_finite);
  EXPECT_EQ(outcome(s, s.make(setpoint(1e300))), CommandOutcome::setpoint_out_of_range);
  EXPECT_EQ(outcome(s, s.make(setpoint(1000 * kRadPerDeg))), CommandOutcome::setpoint_out_of_range);
  EXPECT_EQ(outcome(s, s.make(setpoint(std::nextafter(30 * kRadPerDeg, 1.0)))),
            CommandOutcome::setpoint_out_of_range) << "never clamped";
  CommandFields yaw;
  yaw.set_setpoint = 1;
  yaw.setpoint = {0, 0, 181 * kRadPerDeg};
  EXPECT_EQ(outcome(s, s.make(yaw)), CommandOutcome::setpoint_out_of_range);
  // Not setting the setpoint: its value is not looked at (a NaN there is harmless).
  CommandFields unused;
  unused.setpoint = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
  EXPECT_EQ(outcome(s, s.make(unused)), CommandOutcome::applied);
}

TEST(CommandVerifier, DetailSaysWhatWasWrong) {
  Signer s;
  CommandVerifier v(settings_for(s));
  const auto sp = s.make(setpoint(1000 * kRadPerDeg));
  const Verdict r = v.check(sp.data(), sp.size(), kNow);
  EXPECT_EQ(r.outcome, CommandOutcome::setpoint_out_of_range);
  EXPECT_NE(r.detail.find("roll setpoint 1000 deg is outside +-30 deg"), std::string::npos)
      << r.detail;
  EXPECT_NE(r.detail.find("not clamped"), std::string::npos) << r.detail;
}

TEST(CommandVerifier, ACopyIsAReplayEvenOfARefusedCommand) {
  Signer s;
  CommandVerifier v(settings_for(s));
  CommandFields arm;
  arm.request = 1;
  const auto bytes = s.make(arm);
  EXPECT_TRUE(v.check(bytes.data(), bytes.size(), kNow).ok());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(v.check(bytes.data(), bytes.size(), kNow + 1000 * i).outcome, CommandOutcome::replay);
  }
  // An older counter of the same sender, freshly signed, is a replay too.
  s.counter -= 10;
  EXPECT_EQ(check(v, s.make(arm), kNow).outcome, CommandOutcome::replay);
  // Counter 0 is never valid.
  CommandFields f;
  f.key_id = s.key.id;
  f.sender = 99;
  f.counter = 0;
  f.utime = kNow;
  const auto zero = encode_command(f, "LQDG_COMMAND", &s.key);
  EXPECT_EQ(v.check(zero.data(), zero.size(), kNow).outcome, CommandOutcome::replay);
  // A refused (out-of-range) command spends its counter as well.
  const auto far = s.make(setpoint(1.0));
  s.counter += 100;
  const auto far2 = s.make(setpoint(1.0));
  EXPECT_EQ(v.check(far2.data(), far2.size(), kNow).outcome, CommandOutcome::setpoint_out_of_range);
  EXPECT_EQ(v.check(far2.data(), far2.size(), kNow).outcome, CommandOutcome::replay);
  EXPECT_EQ(v.check(far.data(), far.size(), kNow).outcome, CommandOutcome::replay);
}

TEST(CommandVerifier, TheStateFileRefusesYesterdaysCaptureAfterARestart) {
  Signer s;
  CommandFields arm;
  arm.request = 1;
  const std::int64_t yesterday = kNow - 86'400'000'000;
  const auto captured = s.make(arm, yesterday);
  std::string state;
  {
    VerifierSettings st = settings_for(s);
    st.start_wall_us = yesterday - 1'000'000;
    CommandVerifier fw(st);
    ASSERT_TRUE(fw.check(captured.data(), captured.size(), yesterday).ok());
    state = fw.guard().to_text();
  }
  // Today, with the board's clock set back to yesterday (no NTP yet): the window alone would
  // let the capture through; the restored counter does not.
  VerifierSettings st = settings_for(s);
  st.start_wall_us = yesterday - 2'000'000;
  CommandVerifier today(st);
  EXPECT_EQ(today.check(captured.data(), captured.size(), yesterday).outcome,
            CommandOutcome::applied)
      << "without the state file";
  CommandVerifier restored(st);
  ASSERT_TRUE(restored.guard().from_text(state, "counters"));
  EXPECT_EQ(restored.check(captured.data(), captured.size(), yesterday).outcome,
            CommandOutcome::replay);
  // With the clock right, the window refuses it too (and the counter first).
  EXPECT_EQ(restored.check(captured.data(), captured.size(), kNow).outcome, CommandOutcome::replay);
  CommandVerifier fresh(settings_for(s));
  EXPECT_EQ(fresh.check(captured.data(), captured.size(), kNow).outcome, CommandOutcome::stale);
}

TEST(CommandVerifier, RateLimitSparesDisarmsAndNoKeyRefusesAll) {
  Signer s;
  CommandFields heartbeat, disarm;
  disarm.request = 2;
  EXPECT_EQ(outcome(s, s.make(heartbeat), kNow, false), CommandOutcome::rate_limited);
  EXPECT_EQ(outcome(s, s.make(disarm), kNow, false), CommandOutcome::applied);
  VerifierSettings none = settings_for(s);
  none.keys.clear();
  CommandVerifier v(none);
  EXPECT_EQ(check(v, s.make(disarm), kNow).outcome, CommandOutcome::no_key);
}

TEST(CommandVerifier, InsecureModeChecksEverythingButTheMac) {
  Signer s;
  VerifierSettings st = settings_for(s);
  st.insecure = true;
  st.keys.clear();
  CommandVerifier v(st);
  const auto unsigned_arm = [&] {
    CommandFields f;
    f.request = 1;
    return s.make(f, kNow, false);
  }();
  EXPECT_TRUE(v.check(unsigned_arm.data(), unsigned_arm.size(), kNow).ok());
  EXPECT_EQ(v.check(unsigned_arm.data(), unsigned_arm.size(), kNow).outcome, CommandOutcome::replay);
  EXPECT_EQ(check(v, s.make(setpoint(1.0), kNow, false), kNow).outcome,
            CommandOutcome::setpoint_out_of_range);
  EXPECT_EQ(check(v, s.make(CommandFields{}, kNow - 10'000'000, false), kNow).outcome,
            CommandOutcome::stale);
}

TEST(CommandVerifier, TooManySendersWithinTheWindow) {
  Signer s;
  CommandVerifier v(settings_for(s));
  for (std::uint32_t i = 1; i <= ReplayGuard::kCapacity; ++i) {
    s.sender = i;
    ASSERT_TRUE(check(v, s.make(CommandFields{}), kNow).ok());
  }
  s.sender = 1000;
  EXPECT_EQ(check(v, s.make(CommandFields{}), kNow).outcome,
            CommandOutcome::sender_table_full);
  // 2 windows + 1 s later the first senders' commands are all stale: one may go.
  const std::int64_t later = kNow + 5'000'001;
  EXPECT_TRUE(check(v, s.make(CommandFields{}, later), later).ok());
}

// ---- outcomes ------------------------------------------------------------------------------

TEST(CommandOutcome, NamesSlotsAndWhatTheLoopDidWithARequest) {
  for (int slot = 0; slot < kOutcomeSlots; ++slot) {
    const CommandOutcome o = outcome_of_slot(slot);
    EXPECT_EQ(outcome_slot(o), slot);
    EXPECT_STRNE(to_string(o), "unknown") << slot;
  }
  EXPECT_EQ(outcome_slot(static_cast<CommandOutcome>(50)), -1);
  EXPECT_STREQ(to_string(static_cast<CommandOutcome>(99)), "unknown");
  EXPECT_STREQ(to_string(CommandOutcome::replay), "replay");
  EXPECT_STREQ(to_string(loop_outcome(Reason::not_at_rest)), "not_at_rest");

  const LoopEvent none{};
  const LoopEvent armed{LoopEvent::Kind::transition, LoopState::disarmed, LoopState::arming,
                        Reason::arm_command};
  const LoopEvent refused{LoopEvent::Kind::refusal, LoopState::disarmed, LoopState::disarmed,
                          Reason::esc_missing};
  const LoopEvent disarmed{LoopEvent::Kind::transition, LoopState::armed, LoopState::disarmed,
                           Reason::disarm_command};
  const LoopEvent reset{LoopEvent::Kind::transition, LoopState::failsafe, LoopState::disarmed,
                        Reason::reset_command};
  EXPECT_EQ(request_outcome(Request::arm, armed, LoopState::arming),
            loop_outcome(Reason::arm_command));
  EXPECT_TRUE(accepted(request_outcome(Request::arm, armed, LoopState::arming)));
  EXPECT_EQ(request_outcome(Request::arm, refused, LoopState::disarmed),
            loop_outcome(Reason::esc_missing));
  EXPECT_FALSE(accepted(loop_outcome(Reason::esc_missing)));
  EXPECT_EQ(request_outcome(Request::disarm, disarmed, LoopState::disarmed),
            loop_outcome(Reason::disarm_command));
  EXPECT_EQ(request_outcome(Request::disarm, none, LoopState::disarmed),
            CommandOutcome::already_disarmed);
  EXPECT_EQ(request_outcome(Request::disarm, none, LoopState::failsafe),
            CommandOutcome::still_failsafe);
  EXPECT_TRUE(accepted(CommandOutcome::still_failsafe));
  EXPECT_EQ(request_outcome(Request::reset, reset, LoopState::disarmed),
            loop_outcome(Reason::reset_command));
  EXPECT_EQ(request_outcome(Request::none, none, LoopState::armed), CommandOutcome::applied);
  EXPECT_TRUE(unauthenticated_refusal(CommandOutcome::bad_mac));
  EXPECT_FALSE(unauthenticated_refusal(CommandOutcome::replay));
}

TEST(Quoted, BoundedAndPrintable) {
  EXPECT_EQ(safe_quote("abc"), "'abc'");
  EXPECT_EQ(safe_quote(std::string("a\x1b[2Jb\n", 7)), "'a\\x1b[2Jb\\x0a'");
  const std::string q = safe_quote(std::string(1000, 'x'), 40);
  EXPECT_LE(q.size(), 46U);
  EXPECT_NE(q.find("..."), std::string::npos);
}

}  // namespace
// The command reader's subscription asks the kernel for a larger receive buffer (LCM's udpm
// recv_buf_size) unless the URL says otherwise or is not udpm.
TEST(CommandReaderUrl, AsksForTheReceiveBufferOnlyWhereItMeansSomething) {
  EXPECT_EQ(with_recv_buf_size("udpm://239.255.76.67:7667?ttl=1", 8388608),
            "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=8388608");
  EXPECT_EQ(with_recv_buf_size("udpm://239.255.76.67:7667", 4194304),
            "udpm://239.255.76.67:7667?recv_buf_size=4194304");
  EXPECT_EQ(with_recv_buf_size("udpm://239.255.76.67:7667?recv_buf_size=1000000", 8388608),
            "udpm://239.255.76.67:7667?recv_buf_size=1000000")
      << "the operator's own choice";
  EXPECT_EQ(with_recv_buf_size("memq://", 8388608), "memq://");
  EXPECT_EQ(with_recv_buf_size("file:///tmp/x.lcm?mode=r", 8388608), "file:///tmp/x.lcm?mode=r");
  EXPECT_EQ(with_recv_buf_size("udpm://239.255.76.67:7667?ttl=1", 0), "udpm://239.255.76.67:7667?ttl=1")
      << "rmem_max unreadable: LCM's default";
  EXPECT_GT(kernel_rmem_max(), 0U) << "/proc/sys/net/core/rmem_max";
}

}  // namespace lqdg::host
