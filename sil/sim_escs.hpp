// The rig's four ESCs, simulated: each listens to uavcan.equipment.esc.RawCommand on the bus,
// turns its slot into a rotor speed command (forward-only: raw 0..8191 -> 0..full scale,
// negative -> 0), stops its rotor when commands stop coming, and reports
// uavcan.equipment.esc.Status (50 Hz) and uavcan.protocol.NodeStatus (1 Hz) from its own node
// ID, as a DroneCAN ESC does.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "lqdg/base/units.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/can_id.hpp"
#include "sim_bus.hpp"

namespace lqdg::sil {

struct EscParams {
  std::array<std::uint8_t, 4> node_id{30, 31, 32, 33};
  double full_scale_rad_s = 6000.0 * kRadPerSPerRpm;  ///< esc.full_scale_rpm
  std::uint64_t status_period_us = 20'000;                         ///< 50 Hz
  std::uint64_t node_status_period_us = 1'000'000;
  std::uint64_t command_timeout_us = 100'000;  ///< no command for this long: rotor stops
  std::uint8_t priority = 16;
};

class SimEscs {
 public:
  explicit SimEscs(const EscParams& p) : p_(p) {
    (void)rx_.subscribe(dronecan::RawCommand::kType);
  }

  /// Takes the frames the flight stack sent (RawCommand; the rest is ignored).
  void receive(SimBus& bus) {
    dronecan::CanFrame f{};
    std::uint64_t t = 0;
    while (bus.device_receive(f, t)) {
      if (rx_.accept(t, f).status != dronecan::RxStatus::complete) continue;
      dronecan::RawCommand m{};
      if (dronecan::decode_transfer(rx_.transfer(), m) != dronecan::DecodeStatus::ok) continue;
      for (std::size_t i = 0; i < raw_.size() && i < m.cmd.len; ++i) raw_[i] = m.cmd.items[i];
      last_command_us_ = t;
      have_command_ = true;
      ++commands_;
    }
  }

  /// Rotor speed commands (rad/s) at `now_us`.
  [[nodiscard]] std::array<double, 4> omega_command(std::uint64_t now_us) const {
    std::array<double, 4> w{};
    if (!have_command_ || now_us - last_command_us_ > p_.command_timeout_us) return w;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const double x = static_cast<double>(raw_[i] < 0 ? 0 : raw_[i]) / 8191.0;
      w[i] = x * p_.full_scale_rad_s;
    }
    return w;
  }

  /// Puts due esc.Status and NodeStatus messages on the bus, with the rotors' speeds (rad/s).
  void publish(SimBus& bus, std::uint64_t now_us, const std::array<double, 4>& omega) {
    for (std::size_t i = 0; i < 4; ++i) {
      // staggered: ESC i reports at offset i * period / 4
      const std::uint64_t offset = i * p_.status_period_us / 4;
      if (now_us >= next_status_[i] + offset) {
        dronecan::EscStatusMessage s{};
        s.voltage = 16.0F;
        s.current = static_cast<float>(0.5 + 4.0 * omega[i] / p_.full_scale_rad_s);
        s.temperature = 310.0F;
        s.rpm = static_cast<std::int32_t>(std::lround(rpm_from_rad_s(omega[i])));
        s.power_rating_pct = static_cast<std::uint8_t>(
            std::lround(100.0 * std::fmax(0.0, static_cast<double>(raw_[i])) / 8191.0));
        s.esc_index = static_cast<std::uint8_t>(i);
        send(bus, s, i, now_us);
        next_status_[i] = now_us - offset + p_.status_period_us;
      }
      if (now_us >= next_node_status_[i]) {
        dronecan::NodeStatus ns{};
        ns.uptime_sec = static_cast<std::uint32_t>(now_us / 1'000'000);
        send(bus, ns, i, now_us);
        next_node_status_[i] = now_us + p_.node_status_period_us;
      }
    }
  }

  [[nodiscard]] std::uint64_t commands() const { return commands_; }
  [[nodiscard]] const std::array<std::int32_t, 4>& raw() const { return raw_; }

 private:
  template <typename M>
  void send(SimBus& bus, const M& m, std::size_t esc, std::uint64_t t) {
    std::array<dronecan::CanFrame, 4> frames{};
    dronecan::TransferMeta meta{};
    meta.priority = p_.priority;
    meta.source = p_.node_id[esc];
    std::uint8_t& tid = M::kType.id == dronecan::NodeStatus::kType.id ? tid_status_[esc] : tid_esc_[esc];
    meta.transfer_id = tid;
    tid = static_cast<std::uint8_t>((tid + 1U) & 31U);
    const std::size_t n = dronecan::encode_frames(m, meta, frames);
    for (std::size_t k = 0; k < n; ++k) (void)bus.device_send(frames[k], t);
  }

  EscParams p_;
  dronecan::Receiver<4, dronecan::RawCommand::kType.max_payload, 1> rx_{};
  std::array<std::int32_t, 4> raw_{};
  std::uint64_t last_command_us_ = 0;
  bool have_command_ = false;
  std::uint64_t commands_ = 0;
  std::array<std::uint64_t, 4> next_status_{}, next_node_status_{};
  std::array<std::uint8_t, 4> tid_esc_{}, tid_status_{};
};

}  // namespace lqdg::sil
