// lqdg-candump: DroneCAN transfers from candump logs, one JSON object per line.
//
//   candump -L can0 | lqdg-candump            live
//   lqdg-candump rig-2026-12-01.log | jq .    a recorded log
//
// See src/include/lqdg/host/candump_decode.hpp for the formats it reads and docs/dronecan.md for
// the output.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lqdg/host/candump_decode.hpp"

namespace {

/// One output line; invalid UTF-8 (a node name, a quoted log line) is replaced, not fatal.
void emit(const nlohmann::ordered_json& objects, std::ostream& out, bool flush) {
  for (const auto& o : objects) {
    out << o.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << '\n';
  }
  if (flush && !objects.empty()) out.flush();
}

bool run(std::istream& in, lqdg::host::candump::Decoder& dec, bool flush) {
  std::string line;
  while (std::getline(in, line)) emit(dec.feed(line), std::cout, flush);
  return !in.bad();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Decode DroneCAN (UAVCAN v0) transfers from candump logs into JSON lines.\n"
      "Reads `candump -L` lines such as\n"
      "  (1797104428.403154) can0 1404060A#E80F407B82E80FC3\n"
      "(and candump's default / -ta output) from files or stdin. Prints one JSON object per\n"
      "complete transfer of uavcan.equipment.esc.RawCommand, esc.Status, ahrs.Solution,\n"
      "uavcan.protocol.NodeStatus and GetNodeInfo, and one {\"error\": ...} object per frame or\n"
      "line it rejects. Counts go to stderr at the end. Exit status: 0, or 1 if a file could\n"
      "not be read (rejected frames are reported, not fatal).",
      "lqdg-candump"};
  std::vector<std::string> files;
  bool no_errors = false;
  bool no_unknown = false;
  bool quiet = false;
  bool line_buffered = false;
  std::size_t max_text = 120;
  app.add_option("files", files, "candump log files, '-' for stdin (default: stdin)");
  app.add_flag("--no-errors", no_errors, "print no error objects (they are still counted)");
  app.add_flag("--no-unknown", no_unknown,
               "print no unknown_type errors (frames of data types this tool does not decode)");
  app.add_flag("-q,--quiet", quiet, "no summary on stderr");
  app.add_flag("--line-buffered", line_buffered,
               "flush after every transfer (for `candump -L can0 | lqdg-candump`)");
  app.add_option("--max-text", max_text, "characters of an unparseable line quoted in its error")
      ->check(CLI::Range(0, 4096));
  app.set_version_flag("--version", std::string("lqdg-candump ") + LQDG_VERSION);
  CLI11_PARSE(app, argc, argv);

  lqdg::host::candump::Options opt;
  opt.errors = !no_errors;
  opt.unknown = !no_unknown;
  opt.max_text = max_text;
  lqdg::host::candump::Decoder dec(opt);
  std::ios::sync_with_stdio(false);

  int status = 0;
  if (files.empty()) files.emplace_back("-");
  for (const std::string& name : files) {
    if (name == "-") {
      if (!run(std::cin, dec, line_buffered)) {
        std::cerr << "lqdg-candump: error reading stdin\n";
        status = 1;
      }
      continue;
    }
    std::ifstream in(name, std::ios::binary);
    if (!in) {
      std::cerr << "lqdg-candump: cannot open " << name << "\n";
      status = 1;
      continue;
    }
    if (!run(in, dec, line_buffered)) {
      std::cerr << "lqdg-candump: error reading " << name << "\n";
      status = 1;
    }
  }
  std::cout.flush();
  if (!quiet) std::cerr << lqdg::host::candump::format_summary(dec.summary());
  return status;
}
