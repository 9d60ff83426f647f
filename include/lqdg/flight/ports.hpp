// The flight stack's two ports to the world: the CAN bus (SocketCAN on the board, the simulated
// rig's bus in the SIL, an in-memory bus in tests) and the telemetry sink (a lock-free queue to
// LCM on the board, a recorder in the SIL). Both are small non-blocking interfaces, so the same
// FlightStack (stack.hpp) runs against every implementation (the ros2_control pattern). The loop
// itself reads no clock: each step is given its time by the runner.
#pragma once

#include <cstdint>

#include "lqdg/control/loop.hpp"
#include "lqdg/dronecan/can_id.hpp"

namespace lqdg {

/// The CAN bus as the flight stack sees it (SocketCAN on the board, in memory in tests and the
/// simulator). Neither call may block.
class CanBus {
 public:
  /// The next received frame and when it was received, on the loop's clock (µs); false when
  /// none is waiting.
  virtual bool receive(dronecan::CanFrame& frame, std::uint64_t& rx_us) = 0;
  /// Offers one frame for transmission; false if it cannot be taken now (it is offered again
  /// later: a refused frame is never skipped, so a transfer's frames stay in order).
  virtual bool send(const dronecan::CanFrame& frame) = 0;

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
  ~CanBus() = default;
};

/// Where each step's telemetry record goes. Must not block (the firmware's pushes into a
/// lock-free queue; the simulator's records).
template <typename S>
class TelemetrySink {
 public:
  virtual void publish(const Telemetry<S>& record) = 0;

 protected:
  TelemetrySink() = default;
  TelemetrySink(const TelemetrySink&) = default;
  TelemetrySink& operator=(const TelemetrySink&) = default;
  ~TelemetrySink() = default;
};

}  // namespace lqdg
