// lqdg-candump's decoder (src/include/lqdg/host/candump_decode.hpp): candump lines -> DroneCAN transfers as
// JSON. The reference is tests/data/dronecan_vectors.json (frames and fields made by the PyPI
// `dronecan` package, tools/python/make_dronecan_vectors.py): the frames are written out as a candump
// log and every decoded field must match what the reference decoded.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lqdg/host/candump_decode.hpp"
#include "support/peak_rss.hpp"
#include "support/test_data.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LQDG_TEST_UNDER_ASAN 1
#endif
#endif

namespace {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
namespace cd = lqdg::host::candump;

const json& vectors() {
  static const json v = lqdg::test::test_data_json("dronecan_vectors.json");
  return v;
}

std::string log_line(std::uint64_t t_us, const std::string& iface, std::uint32_t id,
                     const std::string& hex) {
  char ts[40];
  std::snprintf(ts, sizeof ts, "(%llu.%06llu)", static_cast<unsigned long long>(t_us / 1000000),
                static_cast<unsigned long long>(t_us % 1000000));
  char idbuf[12];
  std::snprintf(idbuf, sizeof idbuf, "%08X", static_cast<unsigned>(id));
  std::string data = hex;
  for (char& c : data) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return std::string(ts) + " " + iface + " " + idbuf + "#" + data;
}

/// The float32 bits of a JSON number or of the strings the decoder uses for non-finite values.
std::uint32_t f32_bits(const ojson& v) {
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "inf") return 0x7F800000U;
    if (s == "-inf") return 0xFF800000U;
    return 0x7FC00000U;  // "nan"
  }
  return std::bit_cast<std::uint32_t>(static_cast<float>(v.get<double>()));
}
bool is_nan_bits(std::uint32_t b) { return (b & 0x7F800000U) == 0x7F800000U && (b & 0x7FFFFFU); }

void expect_floats(const ojson& got, const json& want, const std::string& what) {
  ASSERT_TRUE(got.is_array()) << what;
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const auto w = want[i].get<std::uint32_t>();
    const std::uint32_t g = f32_bits(got[i]);
    if (is_nan_bits(w)) {
      EXPECT_TRUE(is_nan_bits(g)) << what << "[" << i << "]";
    } else {
      EXPECT_EQ(g, w) << what << "[" << i << "]: " << got[i].dump();
    }
  }
}

std::vector<std::uint8_t> bytes_of_hex(const std::string& h) {
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) {
    b.push_back(static_cast<std::uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  }
  return b;
}

void expect_node_status(const ojson& g, const json& w) {
  for (const char* k : {"uptime_sec", "health", "mode", "sub_mode", "vendor_specific_status_code"}) {
    EXPECT_EQ(g.at(k).get<std::uint64_t>(), w.at(k).get<std::uint64_t>()) << k;
  }
}

/// Our JSON fields against the reference's decoded fields (its layout: floats as float32
/// bits, Solution's timestamp flattened, byte arrays as hex).
void expect_fields(const std::string& type, const ojson& g, const json& w) {
  if (type == "uavcan.equipment.esc.RawCommand") {
    EXPECT_EQ(g.at("cmd").get<std::vector<int>>(), w.at("cmd").get<std::vector<int>>());
  } else if (type == "uavcan.equipment.esc.Status") {
    for (const char* k : {"error_count", "rpm", "power_rating_pct", "esc_index"}) {
      EXPECT_EQ(g.at(k).get<std::int64_t>(), w.at(k).get<std::int64_t>()) << k;
    }
    for (const char* k : {"voltage", "current", "temperature"}) {
      expect_floats(ojson::array({g.at(k)}), json::array({w.at(k)}), k);
    }
  } else if (type == "uavcan.equipment.ahrs.Solution") {
    EXPECT_EQ(g.at("timestamp").at("usec").get<std::uint64_t>(),
              w.at("timestamp_usec").get<std::uint64_t>());
    for (const char* k : {"orientation_xyzw", "orientation_covariance", "angular_velocity",
                          "angular_velocity_covariance", "linear_acceleration",
                          "linear_acceleration_covariance"}) {
      expect_floats(g.at(k), w.at(k), k);
    }
  } else if (type == "uavcan.protocol.NodeStatus") {
    expect_node_status(g, w);
  } else if (type == "uavcan.protocol.GetNodeInfo.Request") {
    EXPECT_TRUE(g.is_object() && g.empty());
  } else if (type == "uavcan.protocol.GetNodeInfo.Response") {
    expect_node_status(g.at("status"), w.at("status"));
    for (const char* k : {"major", "minor", "optional_field_flags", "vcs_commit", "image_crc"}) {
      EXPECT_EQ(g.at("software_version").at(k).get<std::uint64_t>(),
                w.at("software_version").at(k).get<std::uint64_t>())
          << k;
    }
    const ojson& gh = g.at("hardware_version");
    const json& wh = w.at("hardware_version");
    EXPECT_EQ(gh.at("major").get<int>(), wh.at("major").get<int>());
    EXPECT_EQ(gh.at("minor").get<int>(), wh.at("minor").get<int>());
    EXPECT_EQ(gh.at("unique_id").get<std::vector<std::uint8_t>>(),
              bytes_of_hex(wh.at("unique_id").get<std::string>()));
    EXPECT_EQ(gh.at("certificate_of_authenticity").get<std::vector<std::uint8_t>>(),
              bytes_of_hex(wh.at("certificate_of_authenticity").get<std::string>()));
    EXPECT_EQ(g.at("name").get<std::string>(), w.at("name").get<std::string>());
  } else {
    ADD_FAILURE() << "no comparison for " << type;
  }
}

/// Feeds lines and collects every object the decoder printed.
std::vector<ojson> feed_all(cd::Decoder& dec, const std::vector<std::string>& lines) {
  std::vector<ojson> out;
  for (const std::string& l : lines) {
    for (const ojson& o : dec.feed(l)) out.push_back(o);
  }
  return out;
}

// ----------------------------------------------------------------------------------------------

TEST(CandumpParse, LogFormatExactTimestampAndBytes) {
  cd::LogFrame f;
  ASSERT_EQ(cd::parse_line("(1797104428.403154) can0 1404060A#E80F407B82E80FC3", f).value(), cd::LineKind::frame);
  ASSERT_TRUE(f.timestamp_us.has_value());
  EXPECT_EQ(*f.timestamp_us, 1797104428403154ULL);
  EXPECT_EQ(f.iface, "can0");
  EXPECT_EQ(f.id, 0x1404060AU);
  EXPECT_TRUE(f.extended);
  ASSERT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0xE8);
  EXPECT_EQ(f.data[7], 0xC3);
}

TEST(CandumpParse, OtherFormatsAndMarks) {
  cd::LogFrame f;
  // candump default output, with and without -ta timestamps, and a trailing -a ASCII column
  ASSERT_EQ(cd::parse_line("  can0  1404060A   [3]  E8 0F 40", f).value(), cd::LineKind::frame);
  EXPECT_FALSE(f.timestamp_us.has_value());
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[2], 0x40);
  ASSERT_EQ(cd::parse_line(" (0000000001.000020)  vcan1  00000155   [1]  C0   '.'", f).value(), cd::LineKind::frame);
  EXPECT_EQ(*f.timestamp_us, 1000020U);
  EXPECT_EQ(f.iface, "vcan1");
  // a direction mark (candump -x) and CRLF
  ASSERT_EQ(cd::parse_line("(3.5) can0 00000155#C0 R\r\n", f).value(), cd::LineKind::frame);
  EXPECT_EQ(*f.timestamp_us, 3500000U);
  // separators, remote and FD frames, 11-bit IDs
  ASSERT_EQ(cd::parse_line("(1.0) can0 00000155#11.22.33", f).value(), cd::LineKind::frame);
  EXPECT_EQ(f.len, 3);
  ASSERT_EQ(cd::parse_line("(1.0) can0 00000155#R", f).value(), cd::LineKind::frame);
  EXPECT_TRUE(f.remote);
  ASSERT_EQ(cd::parse_line("(1.0) can0 00000155##1112233", f).value(), cd::LineKind::frame);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.len, 3);
  ASSERT_EQ(cd::parse_line("(1.0) can0 7FF#", f).value(), cd::LineKind::frame);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(cd::parse_line("", f).value(), cd::LineKind::skip);
  EXPECT_EQ(cd::parse_line("   \r", f).value(), cd::LineKind::skip);
  EXPECT_EQ(cd::parse_line("# a comment", f).value(), cd::LineKind::skip);
}

TEST(CandumpParse, RejectsWhatIsNotAFrame) {
  const char* bad[] = {
      "(1797104428.403154 can0 1404060A#E8",    // no ')'
      "(17971x4428.4) can0 1404060A#E8",        // timestamp
      "(1.) can0 1404060A#E8",                  // fraction missing
      "(1.0)",                                  // nothing after the timestamp
      "(1.0) can0",                             // no frame
      "(1.0) can0 1404060#E8",                  // 7 hex digits
      "(1.0) can0 1404060G#E8",                 // not hex
      "(1.0) can0 1404060A#E8F",                // odd digits
      "(1.0) can0 1404060A#E80F407B82E80FC3AA", // 9 bytes
      "(1.0) can0 1404060A#E8 trailing",        // text after the frame
      "(1.0) can0 1404060A#R9",                 // RTR length
      "(1.0) can0 1404060A##",                  // FD without flags
      "can0 1404060A [9] 00 01 02 03 04 05 06 07 08",  // classic with 9
      "can0 1404060A [4] 00 01",                // fewer bytes than the length
      "hello world",
      "\xff\xfe\x00binary",
  };
  for (const char* l : bad) {
    cd::LogFrame f;
    const lqdg::host::Result<cd::LineKind> r = cd::parse_line(l, f);
    EXPECT_FALSE(r.ok()) << l;
    EXPECT_NE(r.message(), "") << l;
  }
}

TEST(Candump, EveryReferenceTransferDecodesToTheReferenceFields) {
  const json& v = vectors();
  std::vector<std::string> lines;
  std::uint64_t t = 1797104428000000ULL;
  // 2.5 s apart: a source that reuses a transfer ID later is not a repeat (2 s TID timeout)
  for (const json& tr : v["transfers"]) {
    for (const json& fr : tr["frames"]) {
      lines.push_back(log_line(t, "can0", fr[0].get<std::uint32_t>(), fr[1].get<std::string>()));
      t += 100;
    }
    t += 2'500'000;
  }
  cd::Decoder dec;
  const std::vector<ojson> out = feed_all(dec, lines);
  ASSERT_EQ(out.size(), v["transfers"].size());
  std::map<std::string, int> per_type;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const json& tr = v["transfers"][i];
    const ojson& o = out[i];
    SCOPED_TRACE("transfer " + std::to_string(i) + " " + tr.dump().substr(0, 200));
    ASSERT_FALSE(o.contains("error")) << o.dump();
    const std::string type = tr["type"].get<std::string>();
    EXPECT_EQ(o["type"], type);
    EXPECT_EQ(o["src"].get<int>(), tr["source"].get<int>());
    EXPECT_EQ(o["tid"].get<int>(), tr["transfer_id"].get<int>());
    EXPECT_EQ(o["prio"].get<int>(), tr["priority"].get<int>());
    if (tr["kind"] == "message") {
      EXPECT_TRUE(o["dst"].is_null());
    } else {
      EXPECT_EQ(o["dst"].get<int>(), tr["destination"].get<int>());
    }
    expect_fields(type, o["fields"], tr["decoded"]);
    ++per_type[type];
  }
  const cd::Summary s = dec.summary();
  EXPECT_EQ(s.transfers, v["transfers"].size());
  EXPECT_EQ(s.errors(), 0U);
  EXPECT_EQ(s.lines, lines.size());
  for (const auto& [type, n] : per_type) EXPECT_EQ(s.by_type.at(type), static_cast<unsigned>(n));
}

TEST(Candump, TimestampOfTheFirstFrameExactInJson) {
  cd::Decoder dec;
  // the issue's example frame: a single-frame RawCommand from node 10
  const auto out = feed_all(dec, {"(1797104428.403154) can0 1404060A#E80F407B82E80FC3"});
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].dump(),
            R"({"t":1797104428.403154,"iface":"can0","type":"uavcan.equipment.esc.RawCommand",)"
            R"("dtid":1030,"src":10,"dst":null,"tid":3,"prio":20,)"
            R"("fields":{"cmd":[1000,2000,3000,4000]}})");
}

/// The first multi-frame Solution of the reference, as log lines from `src`.
std::vector<std::pair<std::uint32_t, std::string>> solution_frames() {
  for (const json& tr : vectors()["transfers"]) {
    if (tr["type"] == "uavcan.equipment.ahrs.Solution" && tr["frames"].size() >= 5) {
      std::vector<std::pair<std::uint32_t, std::string>> f;
      for (const json& fr : tr["frames"]) f.emplace_back(fr[0], fr[1]);
      return f;
    }
  }
  return {};
}

TEST(Candump, CorruptedReorderedAndInterleavedTransfers) {
  const auto frames = solution_frames();
  ASSERT_GE(frames.size(), 5U);
  std::vector<std::string> lines;
  std::uint64_t t = 1000000;
  auto put = [&](const std::string& iface, std::size_t i, const std::string& hex) {
    lines.push_back(log_line(t, iface, frames[i].first, hex));
    t += 100;
  };
  // 1: a byte of the third frame flipped -> crc_mismatch on the last frame
  for (std::size_t i = 0; i < frames.size(); ++i) {
    std::string h = frames[i].second;
    if (i == 2) h[0] = h[0] == '0' ? '1' : '0';
    put("can0", i, h);
  }
  t += 2'500'000;
  // 2: frames 1 and 2 swapped -> a toggle error, then the rest missed its start
  std::vector<std::size_t> order{0, 2, 1};
  for (std::size_t i = 3; i < frames.size(); ++i) order.push_back(i);
  for (const std::size_t i : order) put("can0", i, frames[i].second);
  t += 2'500'000;
  // 3: the same transfer on two interfaces, frame by frame interleaved: two good transfers
  for (std::size_t i = 0; i < frames.size(); ++i) {
    put("can0", i, frames[i].second);
    put("can1", i, frames[i].second);
  }
  // 4: the same transfer again at once on can0: a repeat of the delivered TID
  put("can0", 0, frames[0].second);

  cd::Decoder dec;
  const auto out = feed_all(dec, lines);
  std::vector<std::string> errors;
  int good = 0;
  for (const ojson& o : out) {
    if (o.contains("error")) {
      errors.push_back(o["error"]);
      EXPECT_EQ(o["dtid"], 1000);
    } else {
      ++good;
      EXPECT_EQ(o["type"], "uavcan.equipment.ahrs.Solution");
    }
  }
  EXPECT_EQ(good, 2);
  ASSERT_GE(errors.size(), 3U);
  EXPECT_EQ(errors.front(), "crc_mismatch");
  EXPECT_EQ(errors[1], "toggle_error");
  EXPECT_EQ(errors.back(), "unexpected_tid");
  const cd::Summary s = dec.summary();
  EXPECT_EQ(s.by_error.at("crc_mismatch"), 1U);
  EXPECT_EQ(s.by_error.at("toggle_error"), 1U);
  EXPECT_EQ(s.transfers, 2U);
  // every frame is accounted for: kept as part of a transfer, completing one, or an error
  EXPECT_EQ(s.frames, lines.size());
}

TEST(Candump, TruncatedTransferCountedAsUnfinished) {
  const auto frames = solution_frames();
  cd::Decoder dec;
  std::vector<std::string> lines;
  for (std::size_t i = 0; i + 1 < frames.size(); ++i) {
    lines.push_back(log_line(1000 + i, "can0", frames[i].first, frames[i].second));
  }
  EXPECT_TRUE(feed_all(dec, lines).empty());
  EXPECT_EQ(dec.summary().unfinished, 1U);
  EXPECT_NE(cd::format_summary(dec.summary()).find("1 unfinished"), std::string::npos);
}

TEST(Candump, EveryBadLineIsOneErrorWithItsLineNumber) {
  cd::Decoder dec;
  const std::vector<std::string> lines{
      "(1.0) can0 1404060A#E80F407B82E80FC3",  // good
      "garbage",
      "(1.1) can0 123#00",                // 11-bit
      "(1.2) can0 1404060A#R",            // remote
      "(1.3) can0 20000000#0000000000000000",  // error frame
      "(1.4) can0 1404060A##0E80F",       // FD
      "(1.5) can0 1404E30A#C3",           // data type 1251: not one we decode
      "(1.6) can0 1404060A#",             // empty: no tail byte
      "",
  };
  const auto out = feed_all(dec, lines);
  ASSERT_EQ(out.size(), 8U);
  EXPECT_FALSE(out[0].contains("error"));
  const std::vector<std::pair<std::string, int>> want{
      {"unparseable_line", 2}, {"not_dronecan", 3}, {"not_dronecan", 4}, {"not_dronecan", 5},
      {"not_dronecan", 6},     {"unknown_type", 7}, {"malformed_frame", 8}};
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(out[i + 1]["error"], want[i].first) << out[i + 1].dump();
    EXPECT_EQ(out[i + 1]["line"].get<int>(), want[i].second);
  }
  EXPECT_EQ(out[1]["text"], "garbage");
  const cd::Summary s = dec.summary();
  EXPECT_EQ(s.lines, 9U);
  EXPECT_EQ(s.frames, 7U);
  EXPECT_EQ(s.errors(), 7U);
  EXPECT_EQ(s.by_error.at("not_dronecan"), 4U);
}

TEST(Candump, OptionsSilenceErrorsButStillCountThem) {
  cd::Options opt;
  opt.unknown = false;
  cd::Decoder quiet_unknown(opt);
  EXPECT_TRUE(feed_all(quiet_unknown, {"(1.5) can0 1404E30A#C3"}).empty());
  EXPECT_EQ(feed_all(quiet_unknown, {"nonsense"}).size(), 1U);
  EXPECT_EQ(quiet_unknown.summary().by_error.at("unknown_type"), 1U);
  opt.errors = false;
  cd::Decoder silent(opt);
  EXPECT_TRUE(feed_all(silent, {"nonsense", "(1.5) can0 1404E30A#C3"}).empty());
  EXPECT_EQ(silent.summary().errors(), 2U);
}

TEST(Candump, LongAndBinaryLinesAreQuotedShortAndDumpable) {
  cd::Decoder dec;
  const std::string junk = std::string(5000, 'x') + "\xc3\x28";
  const auto out = feed_all(dec, {junk, "\xff\xfe binary\x01"});
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0]["text"].get<std::string>().size(), 120U);
  // invalid UTF-8 must not make the output fail
  for (const ojson& o : out) {
    EXPECT_NO_THROW((void)o.dump(-1, ' ', false, ojson::error_handler_t::replace));
  }
}

// The issue's second severe case: one receiver per interface name, kept forever (a 5 MB log
// of 100,000 distinct names took 2.6 GB). Receivers are now made for the first
// max_interfaces names only; the frames of any other are too_many_interfaces errors.
TEST(CandumpHostile, ADistinctInterfaceOnEveryLineKeepsMemoryBoundedByTheOption) {
  const long before = lqdg::test::peak_rss_kib();
  cd::Decoder dec;  // default: 16 interfaces
  std::uint64_t transfers = 0, errors = 0;
  constexpr int kLines = 100'000;
  for (int i = 0; i < kLines; ++i) {
    const ojson out = dec.feed("(1.0) if" + std::to_string(i) + " 1404060A#E80F407B82E80FC3");
    for (const ojson& o : out) (o.contains("error") ? errors : transfers) += 1;
  }
  const long grew = lqdg::test::peak_rss_kib() - before;
  const cd::Summary sum = dec.summary();
  EXPECT_EQ(sum.transfers, cd::kDefaultMaxInterfaces);
  EXPECT_EQ(transfers, cd::kDefaultMaxInterfaces);
  EXPECT_EQ(sum.by_error.at(cd::kTooManyInterfaces), kLines - cd::kDefaultMaxInterfaces);
  EXPECT_EQ(errors, kLines - cd::kDefaultMaxInterfaces);
  // 16 receivers are well under a MiB; 100,000 of them were gigabytes. Under ASan the peak
  // measures the sanitizer (its quarantine keeps up to 256 MiB of freed blocks, here the
  // 100,000 lines' JSON): there the counts above are the check.
  RecordProperty("peak_rss_growth_kib", static_cast<int>(grew));
#if !defined(__SANITIZE_ADDRESS__) && !defined(LQDG_TEST_UNDER_ASAN)
  EXPECT_LT(grew, 32 * 1024) << "peak RSS grew by " << grew << " KiB";
#endif

  // the option is the bound: 256 interfaces decoded when asked for
  cd::Options opt;
  opt.max_interfaces = cd::kMaxInterfaces;
  opt.errors = false;
  cd::Decoder wide(opt);
  for (int i = 0; i < 1000; ++i) {
    (void)wide.feed("(1.0) if" + std::to_string(i) + " 1404060A#E80F407B82E80FC3");
  }
  EXPECT_EQ(wide.summary().transfers, cd::kMaxInterfaces);
  EXPECT_EQ(wide.summary().by_error.at(cd::kTooManyInterfaces), 1000 - cd::kMaxInterfaces);
}

}  // namespace
