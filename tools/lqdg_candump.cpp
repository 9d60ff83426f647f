// lqdg-candump: DroneCAN transfers from candump logs, one JSON object per line.
//
//   candump -L can0 | lqdg-candump            live
//   lqdg-candump rig-2026-12-01.log | jq .    a recorded log
//
// See src/include/lqdg/host/candump_decode.hpp for the formats it reads and docs/dronecan.md for
// the output. Memory stays bounded whatever the input (a log may be an endless pipe): lines
// are read in place up to kMaxLineBytes (text_file.hpp: LineInput), receivers are kept for at
// most --max-interfaces interfaces.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lqdg/host/candump_decode.hpp"
#include "lqdg/host/cli.hpp"
#include "lqdg/host/text_file.hpp"

namespace {

namespace candump = lqdg::host::candump;
namespace cli = lqdg::host::cli;

constexpr int kExitUnreadable = 1;

/// One output line; invalid UTF-8 (a node name, a quoted log line) is replaced, not fatal.
void emit(const nlohmann::ordered_json& objects, std::string& out) {
  for (const auto& o : objects) {
    out += o.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    out += '\n';
  }
}

/// Decodes every line of `in`; false if reading it failed part way (said on stderr).
bool run(lqdg::host::LineInput& in, candump::Decoder& dec, bool flush) {
  std::string out;
  std::string_view line;
  std::size_t length = 0;
  for (;;) {
    const lqdg::host::LineInput::Status st = in.next(line, length);
    if (st == lqdg::host::LineInput::Status::end) break;
    if (st == lqdg::host::LineInput::Status::error) {
      std::cout << out << std::flush;
      std::cerr << "lqdg-candump: " << in.error_message() << "\n";
      return false;
    }
    emit(st == lqdg::host::LineInput::Status::line ? dec.feed(line)
                                                   : dec.feed_too_long(line, length),
         out);
    if (flush ? !out.empty() : out.size() >= 65536) {
      std::cout << out;
      if (flush) std::cout.flush();
      out.clear();
    }
  }
  std::cout << out;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Decode DroneCAN (UAVCAN v0) transfers from candump logs into JSON lines.\n"
      "Reads `candump -L` lines such as\n"
      "  (1797104428.403154) can0 1404060A#E80F407B82E80FC3\n"
      "(and candump's default / -ta output) from files, pipes or stdin. Prints one JSON object\n"
      "per complete transfer of uavcan.equipment.esc.RawCommand, esc.Status, ahrs.Solution,\n"
      "uavcan.protocol.NodeStatus and GetNodeInfo, and one {\"error\": ...} object per frame or\n"
      "line it rejects. Counts go to stderr at the end.\n"
      "A log is read as a stream, however long: a line longer than 1024 bytes is an\n"
      "unparseable_line error, and frames of more interfaces than --max-interfaces are\n"
      "too_many_interfaces errors, so memory stays bounded whatever the input.",
      "lqdg-candump"};
  app.footer(
      "Exit status: 0 when every input was read (rejected lines and frames are reported, not\n"
      "fatal); 1 if an input could not be read (missing, a directory, a device, empty, a read\n"
      "error; the other inputs are still decoded); 2 for a bad command line.");
  std::vector<std::string> files;
  bool no_errors = false;
  bool no_unknown = false;
  bool quiet = false;
  bool line_buffered = false;
  std::size_t max_text = 120;
  std::size_t max_interfaces = candump::kDefaultMaxInterfaces;
  app.add_option("files", files,
                 "candump logs (regular files, FIFOs), '-' for stdin (default: stdin); read in "
                 "order as one stream");
  app.add_flag("--no-errors", no_errors, "print no error objects (they are still counted)");
  app.add_flag("--no-unknown", no_unknown,
               "print no unknown_type errors (frames of data types this tool does not decode)");
  app.add_flag("-q,--quiet", quiet, "no summary on stderr");
  app.add_flag("--line-buffered", line_buffered,
               "flush after every transfer (for `candump -L can0 | lqdg-candump`)");
  app.add_option("--max-text", max_text, "characters of an unparseable line quoted in its error")
      ->check(cli::integer(0, 4096))
      ->capture_default_str();
  app.add_option("--max-interfaces", max_interfaces,
                 "interfaces decoded, one receiver (about 26 KiB) each; frames of any further "
                 "interface are too_many_interfaces errors")
      ->check(cli::integer(1, static_cast<std::int64_t>(candump::kMaxInterfaces)))
      ->capture_default_str();
  app.set_version_flag("--version", std::string("lqdg-candump ") + LQDG_VERSION);
  if (const auto rc = cli::parse(app, argc, argv)) return *rc;

  candump::Options opt;
  opt.errors = !no_errors;
  opt.unknown = !no_unknown;
  opt.max_text = max_text;
  opt.max_interfaces = max_interfaces;
  candump::Decoder dec(opt);
  std::ios::sync_with_stdio(false);

  int status = 0;
  if (files.empty()) files.emplace_back("-");
  for (const std::string& name : files) {
    lqdg::host::Result<lqdg::host::LineInput> in =
        lqdg::host::LineInput::open(name, "candump log", candump::kMaxLineBytes);
    if (!in) {
      std::cerr << "lqdg-candump: " << in.message() << "\n";
      status = kExitUnreadable;
      continue;
    }
    if (!run(*in, dec, line_buffered)) status = kExitUnreadable;
  }
  std::cout.flush();
  if (!quiet) std::cerr << candump::format_summary(dec.summary());
  return status;
}
