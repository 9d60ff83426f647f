// lqdg-cmd-forge: the other side of tests/net/test_command_netns.sh, someone on the LAN who is
// not the operator. It captures the operator's datagrams and replays them, sends commands
// without a MAC, with another key under the operator's key id, with an unknown key id, with a
// time far from now, with fields out of range (signed with the operator's key, as a buggy
// script of the operator's would), and floods.
//
//   capture --out DIR [--count N] [--timeout S]   every LQDG_COMMAND datagram to DIR/NNN.bin,
//                                                 one line per datagram in DIR/index.txt
//   replay FILE [--times N] [--interval S]        the file's bytes, N times
//   send [--key-file K] [--no-mac] [--time-offset S] [--request N] [--controller N]
//        [--setpoint R,P,Y] [--sender N] [--count N] [--interval S]
//   flood [--count N]                             junk, unsigned, forged, fake disarms, oversized
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "lqdg/host/command_auth.hpp"
#include "lqdg/host/command_lcm.hpp"

namespace {

struct Capture {
  std::string dir;
  int count = 0;
  int n = 0;
  std::ofstream index;
};

void on_capture(const lcm::ReceiveBuffer* rbuf, const std::string&, Capture* c) {
  char name[32];
  std::snprintf(name, sizeof name, "%03d.bin", c->n);
  std::ofstream(c->dir + "/" + name, std::ios::binary)
      .write(static_cast<const char*>(rbuf->data), rbuf->data_size);
  lqdg::host::WireCommand w;
  if (lqdg::host::decode_command(rbuf->data, rbuf->data_size, w)) {
    c->index << name << " request=" << int{w.f.request} << " set_setpoint=" << int{w.f.set_setpoint}
             << " controller=" << int{w.f.controller} << " sender=" << w.f.sender
             << " counter=" << w.f.counter << "\n";
  } else {
    c->index << name << " undecodable\n";
  }
  c->index.flush();
  ++c->n;
}

bool publish(lcm::LCM& lcm, const std::vector<std::uint8_t>& d) {
  return lcm.publish("LQDG_COMMAND", d.data(), static_cast<unsigned>(d.size())) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Forged, replayed and flooded operator commands (test tool).", "lqdg-cmd-forge"};
  std::string url = "udpm://239.255.76.67:7667?ttl=1";
  app.add_option("--lcm-url", url)->capture_default_str();
  app.require_subcommand(1);

  Capture cap;
  double cap_timeout = 60;
  auto* capture = app.add_subcommand("capture", "record the operator's datagrams");
  capture->add_option("--out", cap.dir)->required();
  capture->add_option("--count", cap.count, "stop after N (0: at the timeout)");
  capture->add_option("--timeout", cap_timeout);

  std::string file;
  int times = 1;
  double interval = 0.005;
  auto* replay = app.add_subcommand("replay", "send a captured datagram again");
  replay->add_option("file", file)->required();
  replay->add_option("--times", times);
  replay->add_option("--interval", interval);

  std::string key_file;
  bool no_mac = false;
  double offset = 0;
  int request = 0, controller = -1, count = 1;
  std::uint32_t sender = 31337;
  std::string sp;
  auto* send = app.add_subcommand("send", "craft commands");
  send->add_option("--key-file", key_file, "sign with this file's first key");
  send->add_flag("--no-mac", no_mac);
  send->add_option("--time-offset", offset, "seconds added to the sender time");
  send->add_option("--request", request);
  send->add_option("--controller", controller);
  send->add_option("--setpoint", sp, "R,P,Y in rad (nan, inf, 1e300 allowed)");
  send->add_option("--sender", sender);
  send->add_option("--count", count);
  send->add_option("--interval", interval);

  int flood_count = 10000;
  std::uint32_t flood_key_id = 1;
  auto* flood = app.add_subcommand("flood", "as fast as LCM sends");
  flood->add_option("--count", flood_count);
  flood->add_option("--key-id", flood_key_id, "the key id the forged ones claim (the operator's)");
  CLI11_PARSE(app, argc, argv);

  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::cerr << "lqdg-cmd-forge: LCM cannot open " << url << "\n";
    return 3;
  }
  if (capture->parsed()) {
    std::filesystem::create_directories(cap.dir);
    cap.index.open(cap.dir + "/index.txt", std::ios::app);
    lcm.subscribeFunction("LQDG_COMMAND", &on_capture, &cap);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(cap_timeout);
    while (std::chrono::steady_clock::now() < end && (cap.count == 0 || cap.n < cap.count)) {
      (void)lcm.handleTimeout(100);
    }
    return 0;
  }
  if (replay->parsed()) {
    std::ifstream in(file, std::ios::binary);
    const std::vector<std::uint8_t> d((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
    if (d.empty()) {
      std::cerr << "lqdg-cmd-forge: " << file << ": empty\n";
      return 2;
    }
    for (int i = 0; i < times; ++i) {
      if (!publish(lcm, d)) return 3;
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
    }
    return 0;
  }
  if (send->parsed()) {
    lqdg::host::CommandKey key{};
    if (!key_file.empty()) {
      auto keys = lqdg::host::load_key_file(key_file);
      if (!keys) {
        std::cerr << "lqdg-cmd-forge: " << keys.message() << "\n";
        return 2;
      }
      key = (*keys)[0];
    }
    lqdg::host::CommandFields f;
    f.key_id = key.id;
    f.sender = sender;
    f.request = static_cast<std::int8_t>(request);
    f.controller = static_cast<std::int8_t>(controller);
    if (!sp.empty()) {
      std::stringstream ss(sp);
      std::string part;
      for (std::size_t i = 0; i < 3 && std::getline(ss, part, ','); ++i) f.setpoint[i] = std::strtod(part.c_str(), nullptr);
      f.set_setpoint = 1;
    }
    for (int i = 0; i < count; ++i) {
      f.utime = lqdg::host::wall_clock_us() + static_cast<std::int64_t>(offset * 1e6);
      f.counter = static_cast<std::uint64_t>(lqdg::host::wall_clock_us());
      const auto d = lqdg::host::encode_command(f, "LQDG_COMMAND", no_mac || key_file.empty() ? nullptr : &key);
      if (!publish(lcm, d)) return 3;
      std::this_thread::sleep_for(std::chrono::duration<double>(interval));
    }
    return 0;
  }
  if (flood->parsed()) {
    std::mt19937_64 rng(12);
    lqdg::host::CommandKey fake = lqdg::host::generate_key(flood_key_id);
    for (int i = 0; i < flood_count; ++i) {
      lqdg::host::CommandFields f;
      f.key_id = flood_key_id;
      f.sender = static_cast<std::uint32_t>(rng());
      f.counter = rng();
      f.utime = lqdg::host::wall_clock_us();
      f.request = static_cast<std::int8_t>(rng() % 4);  // a quarter are (fake) disarms
      std::vector<std::uint8_t> d;
      switch (i % 4) {
        case 0: d = lqdg::host::encode_command(f, "LQDG_COMMAND", nullptr); break;
        case 1: d = lqdg::host::encode_command(f, "LQDG_COMMAND", &fake); break;
        case 2: d.resize(rng() % 64); for (auto& b : d) b = static_cast<std::uint8_t>(rng()); break;
        default: d.assign(300, 0xAB); break;  // oversized
      }
      (void)publish(lcm, d);
    }
    return 0;
  }
  return 2;
}
