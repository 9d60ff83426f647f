// Operator commands over LCM (command_lcm.hpp).
#include "lqdg/host/command_lcm.hpp"
#include "lqdg/host/telemetry_lcm.hpp"  // check_url

#include <atomic>
#include <cmath>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "lqdg/base/spsc_queue.hpp"
#include "lqdg_lcm/command_t.hpp"

namespace lqdg::host {

struct LcmCommands::Impl {
  lqdg::SpscQueue<CommandUpdate, 64> queue;
  std::unique_ptr<lcm::LCM> lcm;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> received{0}, invalid{0}, applied{0};

  void on_message(const lcm::ReceiveBuffer* rbuf) {
    received.fetch_add(1, std::memory_order_relaxed);
    lqdg_lcm::command_t m{};
    if (m.decode(rbuf->data, 0, rbuf->data_size) < 0) {
      invalid.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    CommandUpdate u{};
    std::string why;
    if (!command_from_fields(m.request, m.controller, m.set_setpoint != 0, m.setpoint_rad, u,
                             why)) {
      invalid.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    (void)queue.try_push(u);  // a full queue counts the drop
  }
};

bool command_from_fields(std::int8_t request, std::int8_t controller, bool set_setpoint,
                         const double setpoint[3], CommandUpdate& out, std::string& why) {
  if (request < 0 || request > 2) {
    why = "request " + std::to_string(request) + " is not 0 (none), 1 (arm) or 2 (disarm)";
    return false;
  }
  if (controller < -1 || controller >= lqdg::kControllerKindCount) {
    why = "controller " + std::to_string(controller) + " is not -1 (keep) or 0..3";
    return false;
  }
  out = CommandUpdate{};
  out.request = static_cast<lqdg::Request>(request);
  out.set_controller = controller >= 0;
  if (out.set_controller) out.controller = static_cast<lqdg::ControllerKind>(controller);
  out.set_setpoint = set_setpoint;
  if (set_setpoint) {
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(setpoint[i])) {
        why = "setpoint is not finite";
        return false;
      }
      out.setpoint[static_cast<std::size_t>(i)] = setpoint[i];
    }
  }
  return true;
}

LcmCommands::LcmCommands() : impl_(std::make_unique<Impl>()) {}

Result<std::unique_ptr<LcmCommands>> LcmCommands::open(const std::string& url,
                                                       const std::string& prefix) {
  if (const Result<void> u = LcmTelemetry::check_url(url); !u) return u.error();
  std::unique_ptr<LcmCommands> c(new LcmCommands());
  c->channel_ = prefix + "COMMAND";
  c->impl_->lcm = std::make_unique<lcm::LCM>(url);
  if (!c->impl_->lcm->good()) return error("LCM cannot open '" + url + "' for commands");
  Impl* impl = c->impl_.get();
  c->impl_->lcm->subscribeFunction(
      c->channel_,
      +[](const lcm::ReceiveBuffer* rbuf, const std::string&, Impl* self) {
        self->on_message(rbuf);
      },
      impl);
  c->impl_->thread = std::thread([impl] {
    while (!impl->stop.load(std::memory_order_relaxed)) (void)impl->lcm->handleTimeout(100);
  });
  return c;
}

LcmCommands::~LcmCommands() { stop(); }

void LcmCommands::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->stop.store(true, std::memory_order_relaxed);
  impl_->thread.join();
}

int LcmCommands::poll(lqdg::OperatorCommand<double>& cmd) {
  int n = 0;
  CommandUpdate u{};
  cmd.request = lqdg::Request::none;
  while (impl_->queue.try_pop(u)) {
    ++n;
    if (u.request != lqdg::Request::none) cmd.request = u.request;
    if (u.set_controller) cmd.controller = u.controller;
    if (u.set_setpoint) cmd.setpoint = u.setpoint;
  }
  impl_->applied.fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
  return n;
}

LcmCommandCounters LcmCommands::counters() const {
  LcmCommandCounters c;
  c.received = impl_->received.load(std::memory_order_relaxed);
  c.invalid = impl_->invalid.load(std::memory_order_relaxed);
  c.dropped = impl_->queue.dropped();
  c.applied = impl_->applied.load(std::memory_order_relaxed);
  return c;
}

}  // namespace lqdg::host
