// The controller's DroneCAN node: what it sends (RawCommand, NodeStatus at 1 Hz, answers to
// GetNodeInfo) and what it listens to (ahrs.Solution, esc.Status, every node's NodeStatus),
// wired to the AHRS parser, the ESC tracker and a table of live nodes.
//
// DroneCAN requires every node to publish uavcan.protocol.NodeStatus at least once a second
// and to answer uavcan.protocol.GetNodeInfo; tools such as the DroneCAN GUI list a node only
// once it does both (spec, "Application level functions", "Node status reporting" and "Node
// discovery"). A node that has sent no NodeStatus for 3 s (OFFLINE_TIMEOUT_MS), or that says
// MODE_OFFLINE, is offline.
//
// Everything is fixed-size and owned by the object (put it in static storage on the board).
// `on_frame(timestamp_us, can_id, data, len)` is the one receive entry point; frames to send
// collect in `tx()` in bus order (tx_queue.hpp explains the driver contract).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "lqdg/dronecan/ahrs.hpp"
#include "lqdg/dronecan/esc.hpp"
#include "lqdg/dronecan/messages.hpp"
#include "lqdg/dronecan/receiver.hpp"
#include "lqdg/dronecan/tx_queue.hpp"

namespace lqdg::dronecan {

/// What is known about one remote node from its NodeStatus.
struct NodeRecord {
  bool seen = false;
  std::uint64_t last_us = 0;
  NodeStatus status{};
  std::uint32_t restarts = 0;  ///< its uptime went back
};

/// Live nodes, indexed by node ID (1..127).
class NodeTable {
 public:
  static constexpr std::size_t kNodes = 128;

  void on_node_status(std::uint8_t node, const NodeStatus& st, std::uint64_t rx_us) {
    if (node == 0U || node >= kNodes) return;
    NodeRecord& r = nodes_[node];
    if (r.seen && st.uptime_sec < r.status.uptime_sec) ++r.restarts;
    r.seen = true;
    r.last_us = rx_us;
    r.status = st;
  }
  /// Alive: a NodeStatus within the last 3 s that does not say MODE_OFFLINE.
  [[nodiscard]] bool alive(std::uint8_t node, std::uint64_t now_us) const {
    if (node == 0U || node >= kNodes) return false;
    const NodeRecord& r = nodes_[node];
    if (!r.seen || r.status.mode == NodeStatus::kModeOffline) return false;
    return now_us >= r.last_us ? now_us - r.last_us <= NodeStatus::kOfflineTimeoutUs : true;
  }
  [[nodiscard]] std::size_t alive_count(std::uint64_t now_us) const {
    std::size_t n = 0;
    for (std::size_t i = 1; i < kNodes; ++i)
      n += alive(static_cast<std::uint8_t>(i), now_us) ? 1U : 0U;
    return n;
  }
  [[nodiscard]] const NodeRecord& record(std::uint8_t node) const {
    return nodes_[node < kNodes ? node : 0U];
  }

 private:
  std::array<NodeRecord, kNodes> nodes_{};
};

struct NodeSettings {
  std::uint8_t node_id = 10;  ///< the controller's node ID (1..127)
  std::string_view name = "org.lqdg.controller";  // a view of a literal, no heap: allowed
  SoftwareVersion software_version{0, 1, 0, 0, 0};
  std::uint8_t hardware_major = 0;
  std::uint8_t hardware_minor = 0;
  std::array<std::uint8_t, 16> unique_id{};  ///< all zeros: undefined
  std::uint8_t esc_priority = 0;             ///< PX4 sends RawCommand at the highest priority
  std::uint8_t node_status_priority = 31;    ///< ArduPilot: lowest
  /// Responses go out at the request's priority but never above this one, so a tool asking
  /// at priority 0 cannot put an 18-frame answer ahead of the ESC command in our queue.
  std::uint8_t service_priority_floor = 24;
  std::uint64_t node_status_period_us = 1'000'000;  ///< 1 Hz (the spec's slowest)
};

/// A receive filter over the 29-bit CAN ID, as CAN controllers and SocketCAN's CAN_RAW_FILTER
/// apply them: a frame passes when (frame_id & mask) == (id & mask).
struct IdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  [[nodiscard]] constexpr bool accepts(std::uint32_t frame_id) const {
    return (frame_id & mask) == (id & mask);
  }
};

/// The filters a node needs, at most kMax of them.
struct IdFilters {
  static constexpr std::size_t kMax = 3 + kEscCount;
  std::array<IdFilter, kMax> items{};
  std::size_t count = 0;
  constexpr void add(IdFilter f) {
    if (count < kMax) items[count++] = f;
  }
  [[nodiscard]] constexpr bool accepts(std::uint32_t frame_id) const {
    for (std::size_t i = 0; i < count; ++i) {
      if (items[i].accepts(frame_id)) return true;
    }
    return false;
  }
};

namespace filter_mask {
inline constexpr std::uint32_t kService = 0x80U;                ///< service-not-message bit
inline constexpr std::uint32_t kSource = 0x7FU;
inline constexpr std::uint32_t kMessageType = 0xFFFF00U;
inline constexpr std::uint32_t kServiceType = 0xFF0000U;
inline constexpr std::uint32_t kRequest = 0x8000U;
inline constexpr std::uint32_t kDestination = 0x7F00U;
}  // namespace filter_mask

/// Messages of `type` from `source` (0: any source), at any priority.
[[nodiscard]] constexpr IdFilter message_filter(const DataType& type, std::uint8_t source) {
  using namespace filter_mask;
  return IdFilter{(static_cast<std::uint32_t>(type.id) << 8) | (source & kSource),
                  kMessageType | kService | (source != 0U ? kSource : 0U)};
}
/// Requests of service `type` addressed to `destination`, from any node, at any priority.
[[nodiscard]] constexpr IdFilter request_filter(const DataType& type, std::uint8_t destination) {
  using namespace filter_mask;
  return IdFilter{((static_cast<std::uint32_t>(type.id) & 0xFFU) << 16) | kRequest |
                      ((destination & kSource) << 8) | kService,
                  kServiceType | kRequest | kDestination | kService};
}

/// The controller node. S: float on the board, double on Linux.
template <typename S>
class ControllerNode {
 public:
  static constexpr std::size_t kTxCapacity = 64;
  static constexpr std::size_t kSessions = 16;
  static constexpr std::size_t kRxPayload = AhrsSolution::kType.max_payload;
  /// Our own GetNodeInfo answer: no certificate, name ≤ 80 → ≤ 121 bytes, 18 frames.
  static constexpr std::size_t kInfoPayloadMax = 7 + 15 + 18 + 1 + GetNodeInfoResponse::kMaxName;
  static constexpr std::size_t kInfoFramesMax = frames_needed(kInfoPayloadMax);
  static_assert(kInfoFramesMax == 18);

  struct Settings {
    NodeSettings node{};
    AhrsSettings ahrs{};
    EscSettings esc{};
  };

  using Rx = Receiver<kSessions, kRxPayload, 4>;
  using Tx = TxQueue<kTxCapacity>;

  ControllerNode(const Settings& settings, std::uint64_t start_us)
      : settings_(settings),
        rx_(settings.node.node_id),
        ahrs_(settings.ahrs),
        esc_(settings.esc),
        start_us_(start_us) {
    // The AHRS transfers are filtered by source already in the receiver, so frames from other
    // nodes never take a reassembly session. With no AHRS node configured, any node's are
    // reassembled and the parser refuses them (wrong_node, with the node recorded).
    (void)rx_.subscribe(AhrsSolution::kType, settings.ahrs.node_id);
    (void)rx_.subscribe(EscStatusMessage::kType);
    (void)rx_.subscribe(NodeStatus::kType);
    (void)rx_.subscribe(GetNodeInfoRequest::kType);
    info_.software_version = settings.node.software_version;
    info_.hardware_version.major = settings.node.hardware_major;
    info_.hardware_version.minor = settings.node.hardware_minor;
    info_.hardware_version.unique_id = settings.node.unique_id;
    info_.set_name(settings.node.name);
  }

  /// Exactly the CAN IDs this node uses, for the driver's hardware or kernel filters: the
  /// AHRS's Solution (from its node; from any node while none is configured, so the parser can
  /// count and name the sender), each ESC's Status (any node if a slot says 0), NodeStatus
  /// from everyone, and GetNodeInfo requests to us.
  [[nodiscard]] IdFilters receive_filters() const {
    IdFilters f{};
    f.add(message_filter(AhrsSolution::kType, settings_.ahrs.node_id));
    bool any_esc = false;
    for (const std::uint8_t id : settings_.esc.node_id) any_esc = any_esc || id == 0U;
    if (any_esc) {
      f.add(message_filter(EscStatusMessage::kType, 0));
    } else {
      for (std::size_t i = 0; i < kEscCount; ++i) {
        const std::uint8_t id = settings_.esc.node_id[i];
        bool seen = false;
        for (std::size_t j = 0; j < i; ++j) seen = seen || settings_.esc.node_id[j] == id;
        if (!seen) f.add(message_filter(EscStatusMessage::kType, id));
      }
    }
    f.add(message_filter(NodeStatus::kType, 0));
    f.add(request_filter(GetNodeInfoRequest::kType, settings_.node.node_id));
    return f;
  }

  /// One received frame (see Receiver::accept).
  RxResult on_frame(std::uint64_t timestamp_us, std::uint32_t can_id, const std::uint8_t* data,
                    std::size_t len) {
    const RxResult r = rx_.accept(timestamp_us, can_id, data, len);
    if (r.status != RxStatus::complete) return r;
    const RxTransfer& t = rx_.transfer();
    if (t.meta.kind == TransferKind::message) {
      switch (t.meta.data_type_id) {
        case AhrsSolution::kType.id:
          (void)ahrs_.accept(t, timestamp_us);
          break;
        case EscStatusMessage::kType.id:
          (void)esc_.accept(t);
          break;
        case NodeStatus::kType.id: {
          NodeStatus st{};
          if (decode_transfer(t, st) == DecodeStatus::ok) {
            nodes_.on_node_status(t.meta.source, st, t.timestamp_us);
            esc_.on_node_status(t.meta.source, st, t.timestamp_us);
          } else {
            ++decode_errors_;
          }
          break;
        }
        default:
          break;
      }
    } else if (t.meta.kind == TransferKind::request &&
               t.meta.data_type_id == GetNodeInfoRequest::kType.id) {
      answer_get_node_info(t.meta, timestamp_us);
    }
    return r;
  }
  RxResult on_frame(std::uint64_t timestamp_us, const CanFrame& f) {
    return on_frame(timestamp_us, f.id, f.data.data(), f.len);
  }

  /// Queues the loop's four ESC commands as one RawCommand; it replaces a RawCommand still
  /// waiting in the queue (tx().replaced() counts those). False if the queue is full.
  bool send_esc_command(const std::array<std::uint16_t, kEscCount>& cmd) {
    std::array<CanFrame, 1> f{};
    const TransferMeta meta = message_meta(settings_.node.esc_priority, esc_tid_);
    if (encode_frames(make_raw_command(cmd), meta, f) != 1U) return false;
    if (!tx_.push_latest(f[0])) return false;
    esc_tid_ = next_tid(esc_tid_);
    return true;
  }

  /// Call every loop step (or at least every few ms): queues NodeStatus when it is due.
  void poll(std::uint64_t now_us) {
    if (status_sent_ && now_us >= last_status_us_ &&
        now_us - last_status_us_ < settings_.node.node_status_period_us) {
      return;
    }
    std::array<CanFrame, 1> f{};
    const TransferMeta meta = message_meta(settings_.node.node_status_priority, status_tid_);
    if (encode_frames(own_status(now_us), meta, f) == 1U && tx_.push(f)) {
      status_tid_ = next_tid(status_tid_);
    }
    // Counted as sent even if the queue was full (refusals are counted there): the next try is
    // one period later, not a burst.
    status_sent_ = true;
    last_status_us_ = now_us;
  }

  /// Our own health and mode, as NodeStatus reports them (e.g. ERROR while in FAILSAFE).
  void set_status(std::uint8_t health, std::uint8_t mode, std::uint16_t vendor_code = 0) {
    health_ = health;
    mode_ = mode;
    vendor_code_ = vendor_code;
  }

  [[nodiscard]] Tx& tx() { return tx_; }
  [[nodiscard]] const Rx& receiver() const { return rx_; }
  [[nodiscard]] const AhrsParser<S>& ahrs() const { return ahrs_; }
  [[nodiscard]] AhrsParser<S>& ahrs() { return ahrs_; }
  [[nodiscard]] const EscTracker<S>& escs() const { return esc_; }
  [[nodiscard]] const NodeTable& nodes() const { return nodes_; }
  [[nodiscard]] const AttitudeSample<S>& attitude() const { return ahrs_.sample(); }
  [[nodiscard]] std::array<EscStatus<S>, kEscCount> esc_status(std::uint64_t now_us) const {
    return esc_.status(now_us);
  }
  [[nodiscard]] std::uint32_t get_node_info_answered() const { return info_answered_; }
  [[nodiscard]] std::uint32_t decode_errors() const { return decode_errors_; }

  [[nodiscard]] NodeStatus own_status(std::uint64_t now_us) const {
    NodeStatus st{};
    const std::uint64_t up = (now_us >= start_us_ ? now_us - start_us_ : 0U) / 1'000'000U;
    st.uptime_sec = static_cast<std::uint32_t>(std::min<std::uint64_t>(up, 0xFFFFFFFFU));
    st.health = health_;
    st.mode = mode_;
    st.vendor_specific_status_code = vendor_code_;
    return st;
  }

 private:
  [[nodiscard]] TransferMeta message_meta(std::uint8_t priority, std::uint8_t tid) const {
    TransferMeta m{};
    m.priority = priority;
    m.source = settings_.node.node_id;
    m.transfer_id = tid;
    return m;
  }
  static std::uint8_t next_tid(std::uint8_t t) {
    return static_cast<std::uint8_t>((t + 1U) & tail::kTransferIdMask);
  }

  void answer_get_node_info(const TransferMeta& req, std::uint64_t now_us) {
    info_.status = own_status(now_us);
    TransferMeta m{};
    m.priority = std::max(req.priority, settings_.node.service_priority_floor);
    m.source = settings_.node.node_id;
    m.destination = req.source;
    m.transfer_id = req.transfer_id;  // a response carries its request's TID
    m.kind = TransferKind::response;
    m.data_type_id = GetNodeInfoResponse::kType.id;
    // Serialized into members, not the stack: 121 + 18 x 16 bytes is a lot for a small stack.
    const std::optional<std::size_t> len = serialize(info_, info_payload_);
    if (!len) return;
    const std::size_t n =
        encode_transfer(m, GetNodeInfoResponse::kType.crc_seed,
                        std::span<const std::uint8_t>(info_payload_.data(), *len), info_frames_);
    if (n != 0U && tx_.push(std::span<const CanFrame>(info_frames_.data(), n))) ++info_answered_;
  }

  Settings settings_;
  Rx rx_;
  Tx tx_{};
  AhrsParser<S> ahrs_;
  EscTracker<S> esc_;
  NodeTable nodes_{};
  GetNodeInfoResponse info_{};  // no certificate; the name is cut to 80 characters
  std::array<std::uint8_t, kInfoPayloadMax> info_payload_{};
  std::array<CanFrame, kInfoFramesMax> info_frames_{};
  std::uint64_t start_us_ = 0;
  std::uint8_t esc_tid_ = 0;
  std::uint8_t status_tid_ = 0;
  bool status_sent_ = false;
  std::uint64_t last_status_us_ = 0;
  std::uint8_t health_ = NodeStatus::kHealthOk;
  std::uint8_t mode_ = NodeStatus::kModeOperational;
  std::uint16_t vendor_code_ = 0;
  std::uint32_t info_answered_ = 0;
  std::uint32_t decode_errors_ = 0;
};

}  // namespace lqdg::dronecan
