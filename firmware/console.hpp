// lqdg-fw's console: the log lines and status lines on stderr, the JSON summary on stdout.
// Their format is an interface (tests/cli/test_lqdg_fw.sh and the VM flight test parse them).
#pragma once

#include <cstdint>

#include "firmware/runner.hpp"
#include "lqdg/host/command_lcm.hpp"

namespace lqdg::firmware {

/// "lqdg-fw: <t> s  ..." for a CAN event, a loop transition or a refusal; t from t0 (µs).
void print_event(const LogEvent& e, std::uint64_t t0);

/// How the command path is set up, for the status line and the summary.
enum class CommandMode : std::uint8_t { off, authenticated, no_key, insecure };
[[nodiscard]] const char* to_string(CommandMode m);

/// One status line: state, controller, attitude, AHRS age, CAN counters, overruns, and the
/// commands accepted and refused ("INSECURE COMMANDS" while they are not authenticated).
void print_status(const Snapshot& s, const host::LcmCommandCounters& cc, CommandMode mode);

/// The summary at exit, one line of JSON on stdout.
void print_summary(const Snapshot& s, const host::LcmCommandCounters& cc, CommandMode mode,
                   std::uint64_t tel_dropped);

}  // namespace lqdg::firmware
