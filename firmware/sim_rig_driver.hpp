// lqdg-fw --sim-rig: the SIL's rig (sil/sim_rig.hpp SimRig: the nonlinear plant, the AHRS model
// and the four ESCs on the in-memory bus, the one rig lqdg-sil and lqdg-rig-sim fly) inside the
// firmware process, flown in real time by the firmware's own loop thread. The flight stack sees
// the rig's bus through SimRig::stack_port() where it would see SocketCAN, so everything else —
// the SCHED_FIFO thread on absolute deadlines, LCM commands and telemetry, the console — is the
// firmware as it runs on the board. For desktops, CI and kernels without SocketCAN.
//
// One control period, on the loop thread (runner.cpp):
//   before_step(now)  the plant from the rig's last time to `now` with the rotor commands of
//                     the previous step held (SimRig::advance: the AHRS measures and sends at
//                     its own times in between), the release and the AHRS cut-off, then the
//                     ESCs' due messages; the rig's clock is now `now`
//   (the flight stack steps on port())
//   after_step()      the ESCs take the stack's RawCommands: the rotor commands for the next
//                     interval
// The plant is integrated in pieces of at most one control period, so a late wake-up (a loaded
// desktop) is integrated as accurately as an on-time one, only later.
//
// The hold: as in lqdg-sil and lqdg-rig-sim, the rig is held at its initial attitude until the
// loop has armed and every rotor is at 90 % of hover speed, then released.
// Nothing here allocates after start(); it is all on the loop thread.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "lqdg/config/rig_config.hpp"
#include "lqdg/flight/ports.hpp"
#include "sil/disturbance.hpp"
#include "sil/sim_rig.hpp"

namespace lqdg::firmware {

struct SimRigOptions {
  std::array<double, 3> initial_deg{};  ///< the attitude the rig is held at until the release
  double ahrs_stop_s = -1.0;            ///< >= 0: the AHRS falls silent this long after release
  double release_fraction = 0.9;        ///< released once every rotor is at this × Ω_mean
};

/// What the rig did, for the status line and the JSON summary (a copy; loop thread only).
struct SimRigStatus {
  bool released = false;
  double release_s = -1.0;          ///< since start(), or -1
  bool ahrs_silent = false;
  std::array<double, 3> angle{};    ///< the true attitude (rad)
  std::uint64_t bus_frames = 0;     ///< frames on the in-memory bus, both directions
  std::uint64_t bus_dropped = 0;    ///< frames a full ring refused (should stay 0)
  std::uint64_t esc_commands = 0;   ///< RawCommand transfers the ESCs took
};

class SimRigDriver {
 public:
  SimRigDriver(const RigConfig& cfg, const SimRigOptions& o, std::uint64_t period_us);

  /// Builds the rig, its clock starting at `t0_us` (the loop's first deadline minus one period).
  void start(std::uint64_t t0_us);
  [[nodiscard]] bool started() const { return rig_ != nullptr; }

  /// The flight stack's side of the in-memory bus (start() first).
  [[nodiscard]] CanBus& port() { return rig_->stack_port(); }

  void before_step(std::uint64_t now_us);
  void after_step();

  /// A release or the AHRS cut-off happened in the last before_step(): one line for the log.
  [[nodiscard]] const char* take_event();

  [[nodiscard]] SimRigStatus status() const;

 private:
  sil::SimRigParams params_;
  SimRigOptions o_;
  std::uint64_t period_us_;
  int substeps_;  ///< RK4 steps per control period (the SIL scenario's default)
  std::uint64_t t0_us_ = 0;
  std::unique_ptr<sil::SimRig> rig_;  ///< on the heap: the bus rings are large
  sil::Disturbance disturbance_{};    ///< none: the operator's commands are the only input
  sil::Vec4 omega_cmd_{};
  bool ahrs_silent_ = false;
  const char* event_ = nullptr;
};

}  // namespace lqdg::firmware
