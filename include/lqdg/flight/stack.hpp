// The flight stack: the controller's DroneCAN node and the control loop, run once per period
// against a CAN bus and a telemetry sink. It is the one piece the firmware (SocketCAN bus,
// LCM sink) and the simulator (the simulated rig's bus, a recording sink) share, so the SIL
// flies exactly the code the rig flies.
//
//   bus ──frames──> ControllerNode ──AttitudeSample, 4 × EscStatus──> ControlLoop
//   bus <──frames── TX queue <── RawCommand (every step), NodeStatus (1 Hz) <──┘
//                                                     telemetry ──> TelemetrySink
//
// One step(): take the frames received since the last step (at most kRxBudget; one stamped after
// the step's time counts as received at it), step the loop,
// queue its ESC command as one RawCommand, let the node queue what is due, hand queued frames
// to the bus in order until it refuses one (that one is offered again next step, never
// skipped), publish the telemetry record. No heap, no exceptions, bounded work per step.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "lqdg/control/loop.hpp"
#include "lqdg/dronecan/node.hpp"
#include "lqdg/flight/ports.hpp"

namespace lqdg {

struct FlightCounters {
  std::uint64_t steps = 0;
  std::uint64_t rx_frames = 0;       ///< frames taken from the bus
  std::uint64_t rx_budget_hits = 0;  ///< steps that left frames on the bus (more than kRxBudget)
  std::uint64_t rx_after_wake = 0;   ///< frames stamped after the step's now_us, taken as now_us
  std::uint64_t tx_frames = 0;       ///< frames the bus accepted
  std::uint64_t tx_refusals = 0;     ///< steps whose TX flush stopped at a refused frame
  std::uint64_t esc_command_refused = 0;  ///< RawCommands the TX queue had no room for
};

template <typename S>
class FlightStack {
 public:
  using Node = dronecan::ControllerNode<S>;
  static constexpr std::size_t kRxBudget = 64;  ///< frames taken per step (≈ 8 Solutions)
  static constexpr std::size_t kTxBudget = Node::kTxCapacity;

  FlightStack(const LoopSetup<S>& setup, const typename Node::Settings& node_settings,
              std::uint64_t start_us)
      : node_(node_settings, start_us), loop_(setup) {}

  /// One control period at `now_us` (the loop clock, µs).
  void step(std::uint64_t now_us, const OperatorCommand<S>& command, CanBus& bus,
            TelemetrySink<S>* sink) {
    ++counters_.steps;
    dronecan::CanFrame f{};
    std::uint64_t rx_us = 0;
    std::size_t n = 0;
    for (; n < kRxBudget && bus.receive(f, rx_us); ++n) {
      // A frame that reached the bus while this step drains it, after the wake-up at now_us,
      // carries a later stamp (SocketCAN's, or the read time). The loop judges its inputs as
      // of now_us and reads a stamp from the future as stale (loop.hpp), so such an AHRS
      // sample or ESC status, the freshest there is, would fail the step. It is taken as
      // received at now_us and counted (rx_after_wake); the order of the stamps is kept.
      if (rx_us > now_us) {
        rx_us = now_us;
        ++counters_.rx_after_wake;
      }
      (void)node_.on_frame(rx_us, f.id, f.data.data(), f.len);
    }
    counters_.rx_frames += n;
    if (n == kRxBudget) ++counters_.rx_budget_hits;

    LoopInputs<S> in{};
    in.now_us = now_us;
    in.ahrs = node_.attitude();
    in.esc = node_.esc_status(now_us);
    in.command = command;
    loop_.step(in, out_);

    // The ESCs get a command every step, zeros while disarmed: a forward-only ESC stops on 0,
    // and one that hears nothing times out on its own.
    if (!node_.send_esc_command(out_.esc_command)) ++counters_.esc_command_refused;
    const bool failsafe = loop_.state() == LoopState::failsafe;
    node_.set_status(failsafe ? dronecan::NodeStatus::kHealthError : dronecan::NodeStatus::kHealthOk,
                     dronecan::NodeStatus::kModeOperational, out_.telemetry.health);
    node_.poll(now_us);
    flush(bus);
    if (sink != nullptr) sink->publish(out_.telemetry);
  }

  /// Hands queued frames to the bus in order until it refuses one (kept for the next try).
  void flush(CanBus& bus) {
    for (std::size_t i = 0; i < kTxBudget; ++i) {
      const dronecan::CanFrame* f = node_.tx().front();
      if (f == nullptr) return;
      if (!bus.send(*f)) {
        ++counters_.tx_refusals;
        return;
      }
      node_.tx().pop();
      ++counters_.tx_frames;
    }
  }

  [[nodiscard]] const LoopOutputs<S>& outputs() const { return out_; }
  [[nodiscard]] const ControlLoop<S>& loop() const { return loop_; }
  [[nodiscard]] const Node& node() const { return node_; }
  [[nodiscard]] Node& node() { return node_; }
  [[nodiscard]] const FlightCounters& counters() const { return counters_; }

 private:
  Node node_;
  ControlLoop<S> loop_;
  LoopOutputs<S> out_{};
  FlightCounters counters_{};
};

}  // namespace lqdg
