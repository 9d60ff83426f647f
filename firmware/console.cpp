// lqdg-fw's console (console.hpp).
#include "firmware/console.hpp"

#include <cstdio>

#include "lqdg/base/units.hpp"

namespace lqdg::firmware {

void print_event(const LogEvent& e, std::uint64_t t0) {
  const double t = static_cast<double>(e.t_us > t0 ? e.t_us - t0 : 0) * 1e-6;
  if (e.text != nullptr) {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  %s\n", t, e.text);
  } else if (e.from_can) {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  CAN %s (detail %u)\n", t,
                 host::to_string(e.can.kind), e.can.detail);
  } else if (e.loop.kind == LoopEvent::Kind::transition) {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  %s -> %s (%s)\n", t, to_string(e.loop.from),
                 to_string(e.loop.to), to_string(e.loop.reason));
  } else {
    std::fprintf(stderr, "lqdg-fw: %8.3f s  refused in %s: %s\n", t, to_string(e.loop.from),
                 to_string(e.loop.reason));
  }
}

const char* to_string(CommandMode m) {
  switch (m) {
    case CommandMode::off: return "off";
    case CommandMode::authenticated: return "authenticated";
    case CommandMode::no_key: return "no_key";
    case CommandMode::insecure: return "insecure";
  }
  return "unknown";
}

void print_status(const Snapshot& s, const host::LcmCommandCounters& cc, CommandMode mode) {
  const char* tag = mode == CommandMode::insecure ? " INSECURE COMMANDS (not authenticated)"
                    : mode == CommandMode::no_key ? " NO KEY (every command refused)"
                                                  : "";
  std::fprintf(stderr,
               "lqdg-fw: %8.3f s  %-8s %-4s roll %+7.2f pitch %+7.2f yaw %+7.2f deg  ahrs age "
               "%5.1f ms | can rx %llu tx %llu aborted %llu %s | overruns %llu | cmds %llu ok "
               "%llu refused%s\n",
               s.t_s, to_string(s.state), to_string(s.controller), s.angle[0] * kDegPerRad,
               s.angle[1] * kDegPerRad, s.angle[2] * kDegPerRad, s.ahrs_age_s * 1e3,
               static_cast<unsigned long long>(s.can.rx_frames),
               static_cast<unsigned long long>(s.tx.frames_written),
               static_cast<unsigned long long>(s.tx.transfers_aborted),
               s.sim ? "sim" : host::to_string(s.bus),
               static_cast<unsigned long long>(s.overruns),
               static_cast<unsigned long long>(cc.accepted),
               static_cast<unsigned long long>(cc.refused), tag);
}

namespace {

void print_latency(const char* name, const host::LatencySummary& l) {
  std::printf("\"%s\": {\"p50\": %.1f, \"p99\": %.1f, \"p99_9\": %.1f, \"max\": %.1f, "
              "\"mean\": %.1f, \"count\": %llu}",
              name, l.p50_us, l.p99_us, l.p999_us, l.max_us, l.mean_us,
              static_cast<unsigned long long>(l.count));
}

}  // namespace

void print_summary(const Snapshot& s, const host::LcmCommandCounters& cc, CommandMode mode,
                   std::uint64_t tel_dropped, const host::LoopTiming& timing) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf(
      "{\"duration_s\": %.3f, \"steps\": %llu, \"overruns\": %llu, \"max_lateness_us\": %llu, "
      "\"final_state\": \"%s\", \"armed\": %s, \"final_angle_deg\": [%.4f, %.4f, %.4f], "
      "\"can\": {\"rx_frames\": %llu, \"rx_kernel_drops\": %llu, \"error_frames\": %llu, "
      "\"outages\": %llu, \"reopens\": %llu, \"frames_written\": %llu, \"transfers_sent\": %llu, "
      "\"transfers_aborted\": %llu, \"busy_refusals\": %llu, \"esc_commands_replaced\": %u, "
      "\"bus\": \"%s\"}, \"tx_refusals\": %llu, \"rx_budget_hits\": %llu, "
      "\"rx_after_wake\": %llu, \"command_mode\": \"%s\", \"commands\": %s, "
      "\"telemetry_dropped\": %llu",
      s.t_s, u(s.steps), u(s.overruns), u(s.max_late_us), to_string(s.state),
      s.armed_once ? "true" : "false", s.angle[0] * kDegPerRad, s.angle[1] * kDegPerRad,
      s.angle[2] * kDegPerRad, u(s.can.rx_frames), u(s.can.rx_kernel_drops),
      u(s.can.error_frames), u(s.can.outages), u(s.can.reopens), u(s.tx.frames_written),
      u(s.tx.transfers_sent), u(s.tx.transfers_aborted), u(s.tx.busy_refusals), s.esc_replaced,
      s.sim ? "sim" : host::to_string(s.bus), u(s.flight.tx_refusals), u(s.flight.rx_budget_hits),
      u(s.flight.rx_after_wake),
      to_string(mode), host::counters_json(cc).c_str(), u(tel_dropped));
  if (s.sim) {
    const SimRigStatus& r = s.sim_rig;
    std::printf(
        ", \"sim_rig\": {\"released\": %s, \"release_s\": %.3f, \"ahrs_silent\": %s, "
        "\"true_angle_deg\": [%.4f, %.4f, %.4f], \"bus_frames\": %llu, \"bus_dropped\": %llu, "
        "\"esc_commands\": %llu}",
        r.released ? "true" : "false", r.release_s, r.ahrs_silent ? "true" : "false",
        r.angle[0] * kDegPerRad, r.angle[1] * kDegPerRad, r.angle[2] * kDegPerRad,
        u(r.bus_frames), u(r.bus_dropped), u(r.esc_commands));
  }
  std::printf(", \"timing\": {\"overruns\": %llu, ",
              u(timing.overruns.load(std::memory_order_relaxed)));
  print_latency("wake_latency_us", timing.wake.summary());
  std::printf(", ");
  print_latency("step_us", timing.step.summary());
  std::printf("}}\n");
}

}  // namespace lqdg::firmware
