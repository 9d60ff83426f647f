// SocketCAN driver (socketcan.hpp; docs/socketcan.md).
#include "lqdg/host/socketcan.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

namespace lqdg::host {

namespace dc = lqdg::dronecan;

std::uint64_t monotonic_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000U +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1'000U;
}

namespace {

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// The interface's flags, or -errno.
int interface_flags(int fd, const std::string& name, short& flags) {
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) return -errno;
  flags = ifr.ifr_flags;
  return 0;
}

}  // namespace

const char* to_string(BusState s) {
  switch (s) {
    case BusState::active: return "error-active";
    case BusState::warning: return "error-warning";
    case BusState::passive: return "error-passive";
    case BusState::bus_off: return "bus-off";
    case BusState::down: return "down";
  }
  return "?";
}

const char* to_string(CanEventKind k) {
  switch (k) {
    case CanEventKind::bus_off: return "bus_off";
    case CanEventKind::error_passive: return "error_passive";
    case CanEventKind::error_warning: return "error_warning";
    case CanEventKind::error_active: return "error_active";
    case CanEventKind::restarted: return "restarted";
    case CanEventKind::controller_overflow: return "controller_overflow";
    case CanEventKind::lost_arbitration: return "lost_arbitration";
    case CanEventKind::protocol_violation: return "protocol_violation";
    case CanEventKind::tx_timeout: return "tx_timeout";
    case CanEventKind::no_ack: return "no_ack";
    case CanEventKind::bus_error: return "bus_error";
    case CanEventKind::transceiver: return "transceiver";
    case CanEventKind::rx_overflow: return "rx_overflow";
    case CanEventKind::interface_down: return "interface_down";
    case CanEventKind::reopened: return "reopened";
  }
  return "?";
}

std::string describe_open_error(const std::string& step, int err, const std::string& interface) {
  const std::string what = std::strerror(err);
  // (a name longer than IFNAMSIZ is refused; a megabyte of it is not quoted whole)
  const std::string i = "'" + (interface.size() > 40 ? interface.substr(0, 40) + "..." : interface) + "'";
  switch (err) {
    case EAFNOSUPPORT:
    case EPROTONOSUPPORT:
      return "this kernel has no SocketCAN (" + step + ": " + what +
             "): load it with `modprobe can-raw` (and `modprobe vcan` for a virtual bus), or "
             "use a kernel built with CONFIG_CAN and CONFIG_CAN_RAW";
    case EPERM:
    case EACCES:
      return "permission denied (" + step + " on " + i + ": " + what +
             "): CAN_RAW needs no privilege on a stock kernel, so a security policy (seccomp, "
             "AppArmor, a container without CAN) is refusing it; run the firmware where it "
             "may open CAN sockets";
    case ENODEV:
    case ENXIO:
      return "no network interface " + i + " (" + step + ": " + what +
             "): `ip -details link show` lists the CAN interfaces; a virtual one is made with "
             "`ip link add dev " + interface + " type vcan`";
    case ENETDOWN:
      return "interface " + i + " is down: bring it up, e.g. `ip link set " + interface +
             " up type can bitrate 1000000` (vcan: `ip link set " + interface + " up`)";
    case ENOTSUP:
      return i + " is not a CAN interface (" + step + ")";
    case ENAMETOOLONG:
      return "interface name " + i + " is longer than " + std::to_string(IFNAMSIZ - 1) +
             " characters";
    default:
      return step + " on " + i + " failed: " + what;
  }
}

SocketCan::SocketCan(SocketCanOptions options, const dc::IdFilters& filters)
    : options_(std::move(options)), filters_(filters), guard_(options_.tx_retry_budget_us) {
  // The receive headers are set up once; recvmmsg changes only msg_controllen and msg_flags
  // (and msg_len) of the slots it fills, and refill() puts those back.
  for (std::size_t i = 0; i < kRxBatch; ++i) {
    rx_iov_[i].iov_base = &rx_frames_[i];
    rx_iov_[i].iov_len = sizeof(can_frame);
    msghdr& h = rx_msgs_[i].msg_hdr;
    h.msg_iov = &rx_iov_[i];
    h.msg_iovlen = 1;
    h.msg_control = rx_control_[i].data();
    h.msg_controllen = rx_control_[i].size();
  }
}

SocketCan::~SocketCan() { close_socket(); }

Result<void> SocketCan::open() {
  if (open_socket()) return ok();
  return lqdg::host::error(SocketCan::error());
}

std::string SocketCan::error() const {
  return error_step_ == nullptr ? std::string()
                                : describe_open_error(error_step_, error_errno_, options_.interface);
}

// No allocation here (it runs in the loop while the driver looks for a lost interface): a
// failure is kept as the failing call and its errno, and error() words it when asked.
bool SocketCan::open_socket() {
  close_socket();
  error_step_ = nullptr;
  error_errno_ = 0;
  const std::string& name = options_.interface;
  if (name.empty() || name.size() >= IFNAMSIZ) {
    error_step_ = "interface";
    error_errno_ = ENAMETOOLONG;
    return false;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    error_step_ = "socket(PF_CAN, SOCK_RAW, CAN_RAW)";
    error_errno_ = errno;
    return false;
  }
  auto fail = [&](const char* step, int err) {
    error_step_ = step;
    error_errno_ = err;
    ::close(fd);
    return false;
  };

  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail("interface lookup", errno);
  const int ifindex = ifr.ifr_ifindex;
  if (ioctl(fd, SIOCGIFHWADDR, &ifr) < 0) return fail("interface type", errno);
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) return fail("interface type", ENOTSUP);
  short flags = 0;
  if (const int r = interface_flags(fd, name, flags); r < 0) return fail("interface flags", -r);
  if ((flags & IFF_UP) == 0) return fail("interface flags", ENETDOWN);

  // Kernel filters: extended data frames with the node's IDs only. Error frames: all classes.
  std::array<can_filter, dc::IdFilters::kMax> kf{};
  for (std::size_t i = 0; i < filters_.count; ++i) {
    kf[i].can_id = (filters_.items[i].id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    kf[i].can_mask = (filters_.items[i].mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                 static_cast<socklen_t>(filters_.count * sizeof(can_filter))) < 0) {
    return fail("CAN_RAW_FILTER", errno);
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    return fail("CAN_RAW_ERR_FILTER", errno);
  }
  const int on = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) < 0) {
    return fail("SO_TIMESTAMPNS", errno);
  }
  if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) < 0) {
    return fail("SO_RXQ_OVFL", errno);
  }
  if (options_.rx_buffer_bytes > 0) {
    const int b = options_.rx_buffer_bytes;
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &b, sizeof(b)) < 0 &&
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &b, sizeof(b)) < 0) {
      return fail("SO_RCVBUF", errno);
    }
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    return fail("bind", errno);
  }
  fd_ = fd;
  last_rxq_ovfl_ = 0;
  state_ = BusState::active;
  outage_ = false;
  return true;
}

void SocketCan::close_socket() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  batch_size_ = batch_next_ = 0;
}

bool SocketCan::receive(dc::CanFrame& frame, std::uint64_t& rx_us) {
  if (batch_next_ == batch_size_) {
    if (drained_) {  // the last read emptied the socket: no second system call this step
      drained_ = false;
      return false;
    }
    if (!refill()) return false;
  }
  frame = batch_[batch_next_].frame;
  rx_us = batch_[batch_next_].t_us;
  ++batch_next_;
  return true;
}

bool SocketCan::refill() {
  batch_size_ = batch_next_ = 0;
  drained_ = false;
  if (outage_ || fd_ < 0) {
    try_reopen(monotonic_us());
    if (outage_ || fd_ < 0) return false;
  }
  const int n = recvmmsg(fd_, rx_msgs_.data(), static_cast<unsigned>(kRxBatch), MSG_DONTWAIT,
                         nullptr);
  if (n <= 0) {
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      if (errno == ENETDOWN || errno == ENODEV || errno == ENXIO) {
        go_down(errno, monotonic_us());
      } else {
        ++counters_.rx_errors;
      }
    }
    return false;
  }
  // The clocks are read after the frames arrived, so no timestamp is later than `now_us`. The
  // kernel stamps on the real-time clock, the loop runs on the monotonic one: one offset per
  // batch (read next to each other, they agree to a microsecond or so).
  const std::uint64_t now_us = monotonic_us();
  const std::int64_t offset_ns = realtime_ns() - static_cast<std::int64_t>(now_us) * 1'000;
  ++counters_.rx_batches;
  drained_ = static_cast<std::size_t>(n) < kRxBatch;
  for (int i = 0; i < n; ++i) {
    msghdr& h = rx_msgs_[static_cast<std::size_t>(i)].msg_hdr;
    const can_frame& cf = rx_frames_[static_cast<std::size_t>(i)];
    std::uint64_t t_us = now_us;
    bool stamped = false;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        const std::int64_t mono_ns =
            static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec - offset_ns;
        // Never in the future, never before the epoch of the monotonic clock.
        t_us = std::min<std::uint64_t>(
            now_us, static_cast<std::uint64_t>(std::max<std::int64_t>(mono_ns, 0) / 1'000));
        stamped = true;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        if (drops != last_rxq_ovfl_ && discarding_) {
          last_rxq_ovfl_ = drops;
        } else if (drops != last_rxq_ovfl_) {
          const std::uint32_t d = drops - last_rxq_ovfl_;  // the kernel's counter wraps
          counters_.rx_kernel_drops += d;
          last_rxq_ovfl_ = drops;
          push_event(CanEvent{now_us, CanEventKind::rx_overflow, d});
        }
      }
    }
    if ((cf.can_id & CAN_ERR_FLAG) != 0U) {
      on_error_frame(cf.data, cf.can_id, t_us);
      continue;
    }
    if ((cf.can_id & CAN_EFF_FLAG) == 0U || (cf.can_id & CAN_RTR_FLAG) != 0U || cf.can_dlc > 8U ||
        rx_msgs_[static_cast<std::size_t>(i)].msg_len < sizeof(can_frame)) {
      ++counters_.rx_refused;
      continue;
    }
    const std::uint32_t id = cf.can_id & CAN_EFF_MASK;
    if (!filters_.accepts(id)) ++counters_.rx_unfiltered;  // the kernel filter let it through?
    if (!stamped) ++counters_.rx_no_timestamp;
    RxItem& item = batch_[batch_size_++];
    item.frame.id = id;
    item.frame.len = cf.can_dlc;
    item.frame.data = {};
    std::copy_n(cf.data, cf.can_dlc, item.frame.data.begin());
    item.t_us = t_us;
  }
  for (int i = 0; i < n; ++i) {
    msghdr& h = rx_msgs_[static_cast<std::size_t>(i)].msg_hdr;
    h.msg_controllen = rx_control_[static_cast<std::size_t>(i)].size();
    h.msg_flags = 0;
  }
  counters_.rx_frames += batch_size_;
  if (batch_size_ == 0) drained_ = false;  // only error or refused frames: read again next call
  return batch_size_ > 0;
}

std::size_t SocketCan::discard_backlog() {
  std::size_t n = batch_size_ - batch_next_;
  discarding_ = true;
  const SocketCanCounters before = counters_;
  while (refill()) n += batch_size_;
  discarding_ = false;
  drained_ = false;
  // Not received, not errors: put the receive counters back (health events still count).
  counters_.rx_frames = before.rx_frames;
  counters_.rx_batches = before.rx_batches;
  counters_.rx_no_timestamp = before.rx_no_timestamp;
  batch_size_ = batch_next_ = 0;
  return n;
}

void SocketCan::on_error_frame(const std::uint8_t* data, std::uint32_t can_id,
                               std::uint64_t t_us) {
  ++counters_.error_frames;
  const std::uint32_t cls = can_id & CAN_ERR_MASK;
  if ((cls & CAN_ERR_TX_TIMEOUT) != 0U) {
    ++counters_.tx_timeouts;
    push_event(CanEvent{t_us, CanEventKind::tx_timeout, 0});
  }
  if ((cls & CAN_ERR_LOSTARB) != 0U) {
    ++counters_.lost_arbitration;
    push_event(CanEvent{t_us, CanEventKind::lost_arbitration, data[0]});
  }
  if ((cls & CAN_ERR_CRTL) != 0U) {
    const std::uint8_t c = data[1];
    if ((c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0U) {
      ++counters_.controller_problems;
      push_event(CanEvent{t_us, CanEventKind::controller_overflow, c});
    }
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0U) {
      ++counters_.error_passive;
      set_state(BusState::passive, t_us);
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0U) {
      ++counters_.error_warning;
      set_state(BusState::warning, t_us);
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0U) {
      set_state(BusState::active, t_us);
    }
  }
  if ((cls & CAN_ERR_PROT) != 0U) {
    ++counters_.protocol_violations;
    push_event(CanEvent{t_us, CanEventKind::protocol_violation,
                        static_cast<std::uint32_t>(data[2]) << 8 | data[3]});
  }
  if ((cls & CAN_ERR_TRX) != 0U) {
    push_event(CanEvent{t_us, CanEventKind::transceiver, data[4]});
  }
  if ((cls & CAN_ERR_ACK) != 0U) {
    ++counters_.no_ack;
    push_event(CanEvent{t_us, CanEventKind::no_ack, 0});
  }
  if ((cls & CAN_ERR_BUSERROR) != 0U) {
    ++counters_.bus_errors;
    push_event(CanEvent{t_us, CanEventKind::bus_error, 0});
  }
  if ((cls & CAN_ERR_BUSOFF) != 0U) {
    ++counters_.bus_off;
    set_state(BusState::bus_off, t_us);
  }
  if ((cls & CAN_ERR_RESTARTED) != 0U) {
    ++counters_.restarts;
    push_event(CanEvent{t_us, CanEventKind::restarted, 0});
    set_state(BusState::active, t_us);
  }
}

void SocketCan::set_state(BusState s, std::uint64_t t_us) {
  if (s == state_) return;
  state_ = s;
  switch (s) {
    case BusState::active: push_event(CanEvent{t_us, CanEventKind::error_active, 0}); break;
    case BusState::warning: push_event(CanEvent{t_us, CanEventKind::error_warning, 0}); break;
    case BusState::passive: push_event(CanEvent{t_us, CanEventKind::error_passive, 0}); break;
    case BusState::bus_off: push_event(CanEvent{t_us, CanEventKind::bus_off, 0}); break;
    case BusState::down: break;  // reported as interface_down with its errno
  }
}

void SocketCan::go_down(int err, std::uint64_t t_us) {
  if (outage_) return;
  outage_ = true;
  state_ = BusState::down;
  ++counters_.outages;
  last_reopen_try_us_ = t_us;
  push_event(CanEvent{t_us, CanEventKind::interface_down, static_cast<std::uint32_t>(err)});
}

void SocketCan::try_reopen(std::uint64_t now_us) {
  if (now_us - last_reopen_try_us_ < options_.reopen_interval_us) return;
  last_reopen_try_us_ = now_us;
  ++counters_.reopen_attempts;
  if (open_socket()) {
    ++counters_.reopens;
    push_event(CanEvent{now_us, CanEventKind::reopened, 0});
  } else {
    outage_ = true;
    state_ = BusState::down;
  }
}

void SocketCan::push_event(CanEvent e) {
  if (event_count_ == kEventCapacity) {
    ++counters_.events_lost;
    return;
  }
  events_[(event_head_ + event_count_) % kEventCapacity] = e;
  ++event_count_;
}

bool SocketCan::pop_event(CanEvent& event) {
  if (event_count_ == 0) return false;
  event = events_[event_head_];
  event_head_ = (event_head_ + 1) % kEventCapacity;
  --event_count_;
  return true;
}

bool SocketCan::send(const dc::CanFrame& frame) {
  return guard_.offer(frame, monotonic_us(),
                      [this](const dc::CanFrame& f) { return write_frame(f); });
}

dc::WriteResult SocketCan::write_frame(const dc::CanFrame& f) {
  if (outage_ || fd_ < 0) return dc::WriteResult::failed;
  can_frame cf{};
  cf.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  cf.can_dlc = std::min<std::uint8_t>(f.len, 8);
  std::copy_n(f.data.begin(), cf.can_dlc, cf.data);
  const ssize_t n = ::send(fd_, &cf, sizeof(cf), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(cf))) return dc::WriteResult::ok;
  const int err = n < 0 ? errno : EIO;
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case ENOBUFS:
    case EINTR:
      return dc::WriteResult::busy;
    case ENETDOWN:
    case ENODEV:
    case ENXIO:
      go_down(err, monotonic_us());
      return dc::WriteResult::failed;
    default:
      ++counters_.tx_write_errors;
      return dc::WriteResult::failed;
  }
}

}  // namespace lqdg::host
