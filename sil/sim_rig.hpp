// The simulated rig as the flight controller meets it: the gimbal with its four rotors
// (plant.hpp), the AHRS (ahrs_model.hpp) and the four ESCs (sim_escs.hpp) on the device side of
// a simulated CAN bus (sim_bus.hpp), and the gimbal lock an operator holds the rig with until
// it is released. lqdg-sil (simulation.hpp, the flight stack in the same process) and
// lqdg-rig-sim (the bus bridged to SocketCAN for lqdg-fw) fly this one rig.
//
// Clock: the rig's time is the bus clock in µs, set by set_time(); the devices send and listen
// at that time. The rig starts at `start_us`, where the AHRS clock (since_start_s) is 0.
//
// The hold: until release(), every plant step ends with the attitude put back to the initial
// one and the body rates to zero (the rotors spin up freely), as an operator holds the rig.
// release() lets go with the initial body rates (PlantState::rate of SimRigParams::initial),
// as an operator who gives the rig a push; until then the rig is at rest.
//
// Time can be driven two ways:
//   step_plant() + sample_ahrs()  one plant step, then a measurement if the AHRS model's own
//                                 grid (1/rate_hz from start_us) has one due; a coarse,
//                                 wall-clock driven caller (lqdg-rig-sim);
//   advance()                     the plant over an interval, integrated piecewise between the
//                                 AHRS's events (measurements on a grid of llround(1e6/rate_hz)
//                                 µs from start_us, deliveries latency_s later), each taken
//                                 at its exact time (lqdg-sil).
// A program uses one of the two.
#pragma once

#include <array>
#include <cstdint>

#include "lqdg/config/rig_config.hpp"
#include "sil/ahrs_model.hpp"
#include "sil/disturbance.hpp"
#include "sil/plant.hpp"
#include "sil/sim_bus.hpp"
#include "sil/sim_escs.hpp"

namespace lqdg::sil {

struct SimRigParams {
  PlantParams plant{};
  PlantState initial{};  ///< the state at the start; the hold keeps initial.euler
  AhrsModelParams ahrs{};
  std::uint8_t ahrs_node_id = 0;  ///< the AHRS's DroneCAN node ID
  EscParams escs{};

  /// The rig of `cfg`: PlantParams::from_config, the ESCs' node IDs (can.esc_node_ids, 0 keeps
  /// the default) and full scale (esc.full_scale_rpm), the AHRS at can.ahrs_node_id with the
  /// default AhrsModelParams, at rest and level.
  [[nodiscard]] static SimRigParams from_config(const RigConfig& cfg);
};

/// A state at rest but for the attitude (deg) and body rates (deg/s), converted to rad, rad/s.
[[nodiscard]] PlantState state_from_deg(const std::array<double, 3>& euler_deg,
                                        const std::array<double, 3>& rate_dps = {});

class SimRig {
 public:
  SimRig(const SimRigParams& p, std::uint64_t start_us);
  SimRig(const SimRig&) = delete;  // the stack port refers to the bus inside
  SimRig& operator=(const SimRig&) = delete;

  // --- clock ---
  /// Sets the rig's (the bus's) time: frames stamped later are not yet visible.
  void set_time(std::uint64_t now_us) { bus_.set_time(now_us); }
  [[nodiscard]] std::uint64_t now() const { return bus_.now(); }
  [[nodiscard]] std::uint64_t start_us() const { return start_us_; }
  /// Seconds from the start to `us` (the AHRS model's clock).
  [[nodiscard]] double since_start_s(std::uint64_t us) const {
    return static_cast<double>(us - start_us_) * 1e-6;
  }
  /// Seconds from the release to `us`; before the release, from the start.
  [[nodiscard]] double flight_time_s(std::uint64_t us) const {
    return (static_cast<double>(us) - static_cast<double>(origin_us_)) * 1e-6;
  }

  // --- the bus ---
  /// The flight controller's side of the bus.
  [[nodiscard]] SimBus::StackPort& stack_port() { return port_; }
  [[nodiscard]] const SimBus& bus() const { return bus_; }

  // --- the AHRS ---
  /// A measurement of the present state at now(), if the AHRS model's grid has one due.
  bool sample_ahrs() { return ahrs_.sample(since_start_s(now()), plant_.state()); }
  /// Puts the AHRS Solutions due by now() on the bus, stamped now() (or drops them, silent).
  void deliver_ahrs();
  /// A silent AHRS measures on but sends nothing (a failed sensor or cable).
  void set_ahrs_silent(bool silent) { ahrs_silent_ = silent; }
  [[nodiscard]] const AhrsModel& ahrs() const { return ahrs_; }

  // --- the ESCs ---
  /// Puts the ESCs' due Status and NodeStatus messages on the bus, with the rotors' speeds.
  void publish_escs() { escs_.publish(bus_, now(), plant_.state().omega); }
  /// Takes the ESC commands the controller sent; the rotor speed commands at now() (rad/s).
  [[nodiscard]] Vec4 receive_escs() {
    escs_.receive(bus_);
    return escs_.omega_command(now());
  }
  [[nodiscard]] const SimEscs& escs() const { return escs_; }

  // --- the plant ---
  /// One plant step of dt_s with the rotor commands and torque held; the hold applied after.
  void step_plant(double dt_s, const Vec4& omega_cmd, const Vec3& torque_nm);
  /// The plant from now() to `to_us` with the rotor commands held, piecewise between the
  /// AHRS's measurements and deliveries (taken and put on the bus at their times), `substeps`
  /// RK4 steps over the whole interval shared out by length, the disturbance's mean over each
  /// piece applied after the release (none while held). Ends with now() == to_us. Returns the
  /// disturbance's mean over the interval (N m).
  Vec3 advance(std::uint64_t to_us, const Vec4& omega_cmd, Disturbance& disturbance,
               int substeps);
  [[nodiscard]] const PlantState& state() const { return plant_.state(); }
  [[nodiscard]] const PlantParams& plant_params() const { return plant_.params(); }
  /// Whether every rotor turns at `fraction` × Ω_mean (rig.omega_mean_rpm) or faster.
  [[nodiscard]] bool rotors_at(double fraction) const;

  // --- the hold ---
  [[nodiscard]] bool held() const { return !released_; }
  /// Lets the gimbal go at now() with the initial body rates; flight_time_s counts from here.
  void release();
  [[nodiscard]] std::uint64_t release_us() const { return release_us_; }

 private:
  void hold();

  std::uint64_t start_us_;
  PlantState initial_;
  Plant plant_;
  AhrsModel ahrs_;
  std::uint8_t ahrs_node_id_;
  std::uint8_t ahrs_tid_ = 0;
  bool ahrs_silent_ = false;
  std::uint64_t ahrs_period_us_, ahrs_latency_us_;
  std::uint64_t next_sample_us_;  ///< advance()'s AHRS measurement grid
  SimEscs escs_;
  SimBus bus_;
  SimBus::StackPort port_{bus_};
  bool released_ = false;
  std::uint64_t release_us_ = 0;
  std::uint64_t origin_us_;  ///< flight_time_s's zero: the start, then the release
};

}  // namespace lqdg::sil
