// Operator commands over LCM (lcm/command_t.lcm, channel <prefix>COMMAND): a non-real-time
// thread receives and decodes them and hands them to the control loop through a lock-free
// queue, so the loop only ever does a non-blocking pop.
//
//   LCM thread:  lcm.handleTimeout ─> decode command_t ─> validate ─> SpscQueue (64)
//   loop thread: poll(current)   ─> applies the queued commands to the operator command
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "lqdg/control/loop.hpp"
#include "lqdg/host/result.hpp"

namespace lcm {
class LCM;
}

namespace lqdg::host {

/// One command as the loop applies it.
struct CommandUpdate {
  lqdg::Request request = lqdg::Request::none;
  bool set_controller = false;
  lqdg::ControllerKind controller = lqdg::ControllerKind::lqdg;
  bool set_setpoint = false;
  std::array<double, 3> setpoint{};
};

struct LcmCommandCounters {
  std::uint64_t received = 0;  ///< messages on the channel
  std::uint64_t invalid = 0;   ///< refused: undecodable, unknown request or controller, NaN
  std::uint64_t dropped = 0;   ///< valid but the queue was full
  std::uint64_t applied = 0;   ///< taken by the loop
};

class LcmCommands {
 public:
  static constexpr const char* kDefaultPrefix = "LQDG_";
  /// Subscribes to <prefix>COMMAND on `url` and starts the receiving thread; the reason
  /// instead if LCM cannot open the URL.
  [[nodiscard]] static Result<std::unique_ptr<LcmCommands>> open(const std::string& url,
                                                                 const std::string& prefix);
  ~LcmCommands();
  LcmCommands(const LcmCommands&) = delete;
  LcmCommands& operator=(const LcmCommands&) = delete;

  /// Real-time safe: applies every queued command to `cmd` (requests: the last one wins for
  /// this step; controller and setpoint persist in `cmd`). Returns the number applied.
  int poll(lqdg::OperatorCommand<double>& cmd);

  [[nodiscard]] LcmCommandCounters counters() const;
  [[nodiscard]] std::string channel() const { return channel_; }
  void stop();

 private:
  struct Impl;
  LcmCommands();
  std::string channel_;
  std::unique_ptr<Impl> impl_;
};

/// Validates a decoded command_t's fields into `out`; false with the reason in `why`.
bool command_from_fields(std::int8_t request, std::int8_t controller, bool set_setpoint,
                         const double setpoint[3], CommandUpdate& out, std::string& why);

}  // namespace lqdg::host
