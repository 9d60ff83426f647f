// The controller's DroneCAN node (include/lqdg/dronecan/node.hpp): NodeStatus, the ESC command
// and GetNodeInfo it sends, the AHRS, esc.Status and NodeStatus it receives, the table of
// live nodes, and the receive filters it asks the driver for.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "lqdg/dronecan/node.hpp"
#include "support/can_pressure.hpp"
#include "support/dronecan_frames.hpp"

namespace {

namespace dc = lqdg::dronecan;
using namespace lqdg::test;  // the shared helpers (support/dronecan_*.hpp)
constexpr double kPi = std::numbers::pi;
constexpr std::uint8_t kNode = 10;

TEST(DroneCanNode, NodeStatusEsCommandAndGetNodeInfo) {
  dc::ControllerNode<double>::Settings cfg{};
  cfg.node.node_id = 1;
  cfg.ahrs.node_id = 10;
  dc::ControllerNode<double> node(cfg, 1'000'000);

  // a peer that decodes everything the node sends
  dc::Receiver<8, dc::kMaxPayload, 8> peer(127);
  ASSERT_TRUE(peer.subscribe(dc::NodeStatus::kType));
  ASSERT_TRUE(peer.subscribe(dc::RawCommand::kType));
  ASSERT_TRUE(peer.subscribe(dc::GetNodeInfoResponse::kType));
  auto drain = [&](std::uint64_t t) {
    std::vector<Delivered> out;
    while (const dc::CanFrame* f = node.tx().front()) {
      if (peer.accept(t, *f).status == dc::RxStatus::complete) {
        const auto& x = peer.transfer();
        out.push_back({x.meta, x.timestamp_us, Bytes(x.payload.begin(), x.payload.end())});
      }
      node.tx().pop();
    }
    return out;
  };

  node.poll(1'000'000);
  node.poll(1'500'000);  // not yet
  auto out = drain(1);
  ASSERT_EQ(out.size(), 1U);
  dc::NodeStatus ns{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), ns), dc::DecodeStatus::ok);
  EXPECT_EQ(ns.uptime_sec, 0U);
  EXPECT_EQ(out[0].meta.priority, 31U);
  EXPECT_EQ(out[0].meta.source, 1U);
  node.set_status(dc::NodeStatus::kHealthError, dc::NodeStatus::kModeOperational, 0x1234);
  node.poll(2'000'000);
  out = drain(2);
  ASSERT_EQ(out.size(), 1U);
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), ns), dc::DecodeStatus::ok);
  EXPECT_EQ(ns.uptime_sec, 1U);
  EXPECT_EQ(ns.health, dc::NodeStatus::kHealthError);
  EXPECT_EQ(ns.vendor_specific_status_code, 0x1234U);
  EXPECT_EQ(out[0].meta.transfer_id, 1U);

  // the ESC command jumps ahead of a NodeStatus queued before it
  node.poll(3'000'000);
  EXPECT_TRUE(node.send_esc_command({1000, 2000, 3000, 4000}));
  ASSERT_NE(node.tx().front(), nullptr);
  EXPECT_EQ(node.tx().front()->id, (0x0004060AU & ~0x7FU) | 1U);
  // the notes' RawCommand frame, with this node's tail (TID 0)
  EXPECT_EQ(hex(*node.tx().front()), "e80f407b82e80fc0");
  out = drain(3);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].meta.data_type_id, dc::RawCommand::kType.id);

  // GetNodeInfo from a tool at priority 0: answered at the floor priority with our name
  dc::TransferMeta req{};
  req.kind = dc::TransferKind::request;
  req.priority = 0;
  req.data_type_id = 1;
  req.source = 127;
  req.destination = 1;
  req.transfer_id = 5;
  const std::uint8_t tail = 0xC5;
  node.on_frame(4'000'000, dc::make_can_id(req), &tail, 1);
  EXPECT_EQ(node.get_node_info_answered(), 1U);
  out = drain(4);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].meta.kind, dc::TransferKind::response);
  EXPECT_EQ(out[0].meta.transfer_id, 5U);
  EXPECT_EQ(out[0].meta.priority, 24U);
  EXPECT_EQ(out[0].meta.destination, 127U);
  dc::GetNodeInfoResponse info{};
  ASSERT_EQ(dc::decode_transfer(as_transfer(out[0]), info), dc::DecodeStatus::ok);
  const auto name = info.name.view();
  EXPECT_EQ(std::string(name.begin(), name.end()), "org.lqdg.controller");
  EXPECT_EQ(info.status.uptime_sec, 3U);
  EXPECT_EQ(info.software_version.minor, 1U);
  // a request for another node is not answered
  req.destination = 2;
  node.on_frame(4'100'000, dc::make_can_id(req), &tail, 1);
  EXPECT_EQ(node.get_node_info_answered(), 1U);
}

TEST(DroneCanNode, ReceivesAhrsEscStatusAndTracksNodes) {
  dc::ControllerNode<float>::Settings cfg{};
  cfg.node.node_id = 1;
  cfg.ahrs.node_id = 10;
  dc::ControllerNode<float> node(cfg, 0);
  std::uint64_t t = 50'000'000;
  for (const auto& f : NotesFrames::solution()) node.on_frame(t++, f);
  EXPECT_TRUE(node.attitude().valid);
  EXPECT_NEAR(static_cast<double>(node.attitude().angle[2]), kPi / 2, 1e-6);
  for (const auto& f : NotesFrames::status()) node.on_frame(t++, f);
  const auto e = node.esc_status(t);
  EXPECT_TRUE(e[2].seen);
  EXPECT_EQ(e[2].rpm, -12000.0F);
  EXPECT_FALSE(e[0].seen);
  // NodeStatus from node 10 (the AHRS): alive for 3 s
  for (const auto& f : NotesFrames::node_status()) node.on_frame(t, f);
  EXPECT_TRUE(node.nodes().alive(10, t + 3'000'000));
  EXPECT_FALSE(node.nodes().alive(10, t + 3'000'001));
  EXPECT_EQ(node.nodes().record(10).status.uptime_sec, 1234U);
  EXPECT_EQ(node.nodes().alive_count(t), 1U);
  EXPECT_FALSE(node.nodes().alive(11, t));
  // MODE_OFFLINE: offline at once; an uptime that goes back is a restart
  dc::NodeStatus off{};
  off.uptime_sec = 3;
  off.mode = dc::NodeStatus::kModeOffline;
  std::array<dc::CanFrame, 1> f{};
  dc::TransferMeta m{};
  m.source = 10;
  m.transfer_id = 4;
  ASSERT_EQ(dc::encode_frames(off, m, f), 1U);
  node.on_frame(t + 10, f[0]);
  EXPECT_FALSE(node.nodes().alive(10, t + 10));
  EXPECT_EQ(node.nodes().record(10).restarts, 1U);
  // an AHRS on another node is refused before reassembly
  auto other = NotesFrames::solution();
  for (auto& x : other) x.id = (x.id & ~0x7FU) | 11U;
  for (const auto& x : other) node.on_frame(t + 20, x);
  EXPECT_EQ(node.receiver().counters().count(dc::RxError::wrong_source), other.size());
  EXPECT_EQ(node.ahrs().counters().accepted, 1U);
}

TEST(ReceiveFilters, PassExactlyTheNodesTraffic) {
  dc::ControllerNode<double>::Settings s{};
  s.node.node_id = kNode;
  s.ahrs.node_id = 20;
  s.esc.node_id = {31, 32, 33, 33};
  const dc::IdFilters f = dc::ControllerNode<double>(s, 0).receive_filters();
  EXPECT_EQ(f.count, 6U);  // AHRS, three distinct ESCs, NodeStatus, GetNodeInfo
  auto msg = [](std::uint16_t type, std::uint8_t src, std::uint8_t prio = 8) {
    dc::TransferMeta m{};
    m.data_type_id = type;
    m.source = src;
    m.priority = prio;
    return dc::make_can_id(m);
  };
  auto svc = [](bool request, std::uint8_t type, std::uint8_t src, std::uint8_t dst) {
    dc::TransferMeta m{};
    m.kind = request ? dc::TransferKind::request : dc::TransferKind::response;
    m.data_type_id = type;
    m.source = src;
    m.destination = dst;
    return dc::make_can_id(m);
  };
  EXPECT_TRUE(f.accepts(msg(dc::AhrsSolution::kType.id, 20)));
  EXPECT_TRUE(f.accepts(msg(dc::AhrsSolution::kType.id, 20, 31)));
  EXPECT_FALSE(f.accepts(msg(dc::AhrsSolution::kType.id, 21)));
  EXPECT_TRUE(f.accepts(msg(dc::EscStatusMessage::kType.id, 32)));
  EXPECT_FALSE(f.accepts(msg(dc::EscStatusMessage::kType.id, 34)));
  EXPECT_TRUE(f.accepts(msg(dc::NodeStatus::kType.id, 99)));
  EXPECT_FALSE(f.accepts(msg(dc::RawCommand::kType.id, 20)));
  EXPECT_FALSE(f.accepts(msg(lqdg::test::kPressureType.id, kNode)));
  EXPECT_TRUE(f.accepts(svc(true, dc::GetNodeInfoRequest::kType.id, 5, kNode)));
  EXPECT_FALSE(f.accepts(svc(true, dc::GetNodeInfoRequest::kType.id, 5, kNode + 1)));
  EXPECT_FALSE(f.accepts(svc(false, dc::GetNodeInfoRequest::kType.id, 5, kNode)));
  EXPECT_FALSE(f.accepts(svc(true, 11, 5, kNode)));  // param.GetSet: not served

  s.esc.node_id = {31, 0, 33, 34};  // a slot for any node: one filter for all ESCs
  s.ahrs.node_id = 0;               // no AHRS configured: from anyone (refused by the parser)
  const dc::IdFilters g = dc::ControllerNode<double>(s, 0).receive_filters();
  EXPECT_EQ(g.count, 4U);
  EXPECT_TRUE(g.accepts(msg(dc::EscStatusMessage::kType.id, 77)));
  EXPECT_TRUE(g.accepts(msg(dc::AhrsSolution::kType.id, 77)));
}

}  // namespace
