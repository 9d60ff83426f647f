// The controller node's DroneCAN settings from the rig configuration ([can] in config/rig.toml;
// lqdg::CanConfig). Plain field mapping with the unit conversions; validate() has already
// checked the ranges, and every value is clamped again here so that an unvalidated config can
// never produce an out-of-range node ID.
#pragma once

#include <algorithm>
#include <cstdint>

#include "lqdg/base/units.hpp"
#include "lqdg/config/rig_config.hpp"
#include "lqdg/dronecan/node.hpp"

namespace lqdg::dronecan {

namespace detail {
constexpr std::uint8_t node_id_of(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 127)); }
}  // namespace detail

template <typename S>
[[nodiscard]] typename ControllerNode<S>::Settings node_settings(const RigConfig& cfg) {
  const CanConfig& c = cfg.can;
  typename ControllerNode<S>::Settings s{};
  s.node.node_id = detail::node_id_of(c.node_id);
  s.ahrs.node_id = detail::node_id_of(c.ahrs_node_id);
  s.ahrs.max_rate_rad_s = c.ahrs_max_rate_dps * kRadPerDeg;
  s.ahrs.max_norm_error = c.ahrs_max_norm_error;
  s.ahrs.max_age_us = static_cast<std::uint64_t>(std::max(0.0, c.ahrs_max_age_s) * 1e6 + 0.5);
  s.ahrs.time_base =
      c.ahrs_time_base == AhrsTimeBase::message ? TimeBase::message : TimeBase::reception;
  for (std::size_t i = 0; i < s.esc.node_id.size() && i < c.esc_node_ids.size(); ++i) {
    s.esc.node_id[i] = detail::node_id_of(c.esc_node_ids[i]);
  }
  return s;
}

}  // namespace lqdg::dronecan
