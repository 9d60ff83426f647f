// The Linux SocketCAN driver behind the core's CanBus (include/lqdg/flight/ports.hpp): one CAN_RAW
// socket on one interface, non-blocking, extended frames only, with kernel receive filters for
// exactly the node's CAN IDs, error frames turned into health events, kernel receive
// timestamps, batched receive, and a transmit path that never reorders or silently drops a
// frame of a transfer (dronecan::TxGuard). docs/socketcan.md explains the choices.
//
// Real-time use: after open(), receive() and send() make no allocation and call only
// non-blocking socket functions (recvmmsg, send with MSG_DONTWAIT, and during an outage one
// attempt to re-open per reopen interval: socket, ioctl, setsockopt, bind). error() allocates
// (it words the reason); call it from elsewhere.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include <linux/can.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <ctime>

#include "lqdg/dronecan/node.hpp"
#include "lqdg/dronecan/tx_guard.hpp"
#include "lqdg/flight/stack.hpp"
#include "lqdg/host/result.hpp"

namespace lqdg::host {

struct SocketCanOptions {
  std::string interface = "can0";
  /// How long the bus may refuse frames (ENOBUFS, EAGAIN) before the transfer at the head of
  /// the queue is aborted. 10 ms: five control periods, ~80 frame times at 1 Mbit/s.
  std::uint64_t tx_retry_budget_us = 10'000;
  /// While the interface is down or gone, how often to look for it again.
  std::uint64_t reopen_interval_us = 200'000;
  /// SO_RCVBUF in bytes (0: the kernel's default). Raised with SO_RCVBUFFORCE when permitted.
  int rx_buffer_bytes = 0;
};

/// The CAN controller's state as its error frames (or the driver) report it.
enum class BusState : std::uint8_t { active, warning, passive, bus_off, down };
[[nodiscard]] const char* to_string(BusState s);

enum class CanEventKind : std::uint8_t {
  bus_off,             ///< the controller went bus-off (CAN_ERR_BUSOFF)
  error_passive,       ///< RX or TX error counter ≥ 128
  error_warning,       ///< RX or TX error counter ≥ 96
  error_active,        ///< back to error-active
  restarted,           ///< the controller restarted after bus-off
  controller_overflow, ///< the controller's RX or TX buffer overflowed
  lost_arbitration,    ///< detail: the bit where arbitration was lost (0 = unknown)
  protocol_violation,  ///< detail: type << 8 | location (linux/can/error.h)
  tx_timeout,
  no_ack,
  bus_error,
  transceiver,         ///< detail: the transceiver status byte
  rx_overflow,         ///< the socket's receive queue dropped frames; detail: how many
  interface_down,      ///< detail: errno that showed it (ENETDOWN, ENODEV)
  reopened,            ///< the interface is back and the socket was opened again
};
[[nodiscard]] const char* to_string(CanEventKind k);

struct CanEvent {
  std::uint64_t t_us = 0;  ///< monotonic clock, µs
  CanEventKind kind = CanEventKind::bus_off;
  std::uint32_t detail = 0;
};

struct SocketCanCounters {
  std::uint64_t rx_frames = 0;         ///< data frames given to the node
  std::uint64_t rx_batches = 0;        ///< recvmmsg calls that returned frames
  std::uint64_t rx_kernel_drops = 0;   ///< frames the socket's queue dropped (SO_RXQ_OVFL)
  std::uint64_t rx_refused = 0;        ///< standard, remote or oversized frames (not DroneCAN)
  std::uint64_t rx_unfiltered = 0;     ///< frames outside the node's filters (must stay 0)
  std::uint64_t rx_no_timestamp = 0;   ///< frames without a kernel timestamp (stamped on read)
  std::uint64_t rx_errors = 0;         ///< recvmmsg failures other than "nothing waiting"
  std::uint64_t error_frames = 0;
  std::uint64_t bus_off = 0;
  std::uint64_t error_passive = 0;
  std::uint64_t error_warning = 0;
  std::uint64_t controller_problems = 0;
  std::uint64_t lost_arbitration = 0;
  std::uint64_t protocol_violations = 0;
  std::uint64_t tx_timeouts = 0;
  std::uint64_t no_ack = 0;
  std::uint64_t bus_errors = 0;
  std::uint64_t restarts = 0;
  std::uint64_t tx_write_errors = 0;   ///< writes that failed for a reason other than a full queue
  std::uint64_t outages = 0;           ///< times the interface went down or away
  std::uint64_t reopen_attempts = 0;
  std::uint64_t reopens = 0;
  std::uint64_t events_lost = 0;       ///< health events that found the event queue full
};

/// Monotonic clock in µs: the loop's clock and the time base of rx timestamps.
[[nodiscard]] std::uint64_t monotonic_us();

/// Why opening failed, in words a rig engineer can act on. `step` names the call that failed
/// ("socket", "interface", "bind", ...), `err` its errno.
[[nodiscard]] std::string describe_open_error(const std::string& step, int err,
                                              const std::string& interface);

class SocketCan final : public lqdg::CanBus {
 public:
  static constexpr std::size_t kRxBatch = 32;
  static constexpr std::size_t kEventCapacity = 64;

  SocketCan(SocketCanOptions options, const lqdg::dronecan::IdFilters& filters);
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Opens and configures the socket; the reason instead: no CAN in this kernel, no such
  /// interface, not a CAN interface, interface down, permission denied.
  Result<void> open();
  /// Why the last open (or, during an outage, the last attempt to re-open) failed; empty if it
  /// did not.
  [[nodiscard]] std::string error() const;
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  /// CanBus: the next received data frame and its kernel timestamp on the monotonic clock.
  /// Reads up to kRxBatch frames per system call. A batch that did not fill left the socket
  /// empty, so the call after its last frame returns false without asking again (a loop that
  /// receives until false once per step makes one system call per step, not two). While the
  /// interface is down, looks for it once per reopen interval.
  bool receive(lqdg::dronecan::CanFrame& frame, std::uint64_t& rx_us) override;
  /// CanBus: offers one frame (TxGuard: false = refused for now, offer it again).
  bool send(const lqdg::dronecan::CanFrame& frame) override;

  /// Reads and drops every frame already queued in the socket, and forgets the kernel's drop
  /// count so far: for the moment a control loop starts, when what queued up during start-up
  /// (locking memory can take a while) is stale. Returns the number of frames dropped.
  std::size_t discard_backlog();

  /// The oldest health event not yet taken.
  bool pop_event(CanEvent& event);

  [[nodiscard]] const SocketCanCounters& counters() const { return counters_; }
  [[nodiscard]] const lqdg::dronecan::TxGuardCounters& tx_counters() const {
    return guard_.counters();
  }
  [[nodiscard]] const lqdg::dronecan::TxGuard& tx_guard() const { return guard_; }
  [[nodiscard]] BusState state() const { return state_; }
  [[nodiscard]] const SocketCanOptions& options() const { return options_; }
  /// The socket (for poll() in a test or a driver thread); -1 when closed.
  [[nodiscard]] int fd() const { return fd_; }

 private:
  bool open_socket();
  void close_socket();
  bool refill();
  bool discarding_ = false;
  bool drained_ = false;  ///< the last batch did not fill: the socket was empty after it
  void on_error_frame(const std::uint8_t* data, std::uint32_t can_id, std::uint64_t t_us);
  void set_state(BusState s, std::uint64_t t_us);
  void go_down(int err, std::uint64_t t_us);
  void try_reopen(std::uint64_t now_us);
  void push_event(CanEvent e);
  lqdg::dronecan::WriteResult write_frame(const lqdg::dronecan::CanFrame& f);

  SocketCanOptions options_;
  lqdg::dronecan::IdFilters filters_;
  lqdg::dronecan::TxGuard guard_;
  int fd_ = -1;
  const char* error_step_ = nullptr;  ///< the call that failed last (a literal), or none
  int error_errno_ = 0;
  BusState state_ = BusState::down;
  bool outage_ = false;
  std::uint64_t last_reopen_try_us_ = 0;
  std::uint32_t last_rxq_ovfl_ = 0;

  // One receive batch: frames with their monotonic timestamps, consumed by receive().
  struct RxItem {
    lqdg::dronecan::CanFrame frame{};
    std::uint64_t t_us = 0;
  };
  std::array<RxItem, kRxBatch> batch_{};
  std::size_t batch_size_ = 0, batch_next_ = 0;
  // recvmmsg's headers and buffers: a frame and room for two control messages (the
  // timestamp and the drop counter) per slot.
  static constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec)) +
                                               CMSG_SPACE(sizeof(std::uint32_t)) + 64;
  std::array<mmsghdr, kRxBatch> rx_msgs_{};
  std::array<iovec, kRxBatch> rx_iov_{};
  std::array<can_frame, kRxBatch> rx_frames_{};
  alignas(cmsghdr) std::array<std::array<unsigned char, kControlBytes>, kRxBatch> rx_control_{};

  std::array<CanEvent, kEventCapacity> events_{};
  std::size_t event_head_ = 0, event_count_ = 0;
  SocketCanCounters counters_{};
};

}  // namespace lqdg::host
