// The operator's side of the command link (operator_link.hpp; docs/security.md).
#include "lqdg/host/operator_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <lcm/lcm-cpp.hpp>
#include <sodium.h>

#include "lqdg/base/units.hpp"
#include "lqdg/host/command_lcm.hpp"  // wall_clock_us
#include "lqdg/host/telemetry_lcm.hpp"  // check_url
#include "lqdg/host/text_format.hpp"
#include "lqdg_lcm/telemetry_t.hpp"

namespace lqdg::host {
namespace {

constexpr std::string_view kSenderTag = "lqdg-command-sender-v1";

std::int64_t steady_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// `text` for a terminal: printable ASCII only (an answer comes from the network).
std::string printable(std::string_view text, std::size_t max = 200) {
  std::string s;
  for (char c : text.substr(0, max)) s += (c >= 0x20 && c < 0x7f) ? c : '?';
  return s;
}

/// The sender file's fields; false if it is not one.
bool parse_sender_file(std::string_view text, std::uint32_t& sender, std::uint64_t& counter) {
  bool tag = false, have_sender = false, have_counter = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.empty() || line[0] == '#') continue;
    if (line == kSenderTag) {
      tag = true;
    } else if (line.rfind("sender ", 0) == 0) {
      const std::string_view v = line.substr(7);
      const auto r = std::from_chars(v.data(), v.data() + v.size(), sender);
      have_sender = r.ec == std::errc() && r.ptr == v.data() + v.size() && sender != 0;
    } else if (line.rfind("counter ", 0) == 0) {
      const std::string_view v = line.substr(8);
      const auto r = std::from_chars(v.data(), v.data() + v.size(), counter);
      have_counter = r.ec == std::errc() && r.ptr == v.data() + v.size();
    } else {
      return false;
    }
  }
  return tag && have_sender && have_counter;
}

/// Reads the whole (small) file behind `fd` from its start.
std::string read_all(int fd) {
  std::string s;
  char buf[512];
  off_t at = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buf, sizeof buf, at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0 || s.size() > 4096) break;
    s.append(buf, static_cast<std::size_t>(n));
    at += n;
  }
  return s;
}

bool write_all(int fd, const std::string& text) {
  if (::ftruncate(fd, 0) != 0) return false;
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::pwrite(fd, text.data() + done, text.size() - done, static_cast<off_t>(done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    done += static_cast<std::size_t>(w);
  }
  return true;
}

std::string sender_text(std::uint32_t sender, std::uint64_t counter) {
  return std::string(kSenderTag) +
         "\n# lqdg-cmd: this user's sender id and the last command counter it used with this "
         "key\n" +
         "sender " + std::to_string(sender) + "\ncounter " + std::to_string(counter) + "\n";
}

/// An exclusively locked sender file (the lock goes with the descriptor).
class LockedFile {
 public:
  explicit LockedFile(const std::string& path)
      : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0600)) {
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~LockedFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  LockedFile(const LockedFile&) = delete;
  LockedFile& operator=(const LockedFile&) = delete;
  [[nodiscard]] int fd() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::string default_state_dir() {
  const char* xdg = std::getenv("XDG_STATE_HOME");
  if (xdg != nullptr && xdg[0] == '/') return std::string(xdg) + "/lqdg";
  const char* home = std::getenv("HOME");
  if (home != nullptr && home[0] == '/') return std::string(home) + "/.local/state/lqdg";
  return "";
}

Result<SenderState> SenderState::open(const std::string& dir, std::uint32_t key_id,
                                      std::uint32_t sender) {
  if (dir.empty()) {
    return error("no directory for the sender's counter: set XDG_STATE_HOME or HOME, or give "
                 "--state-dir");
  }
  std::error_code ec;
  const std::filesystem::path d(dir);
  if (d.has_parent_path()) std::filesystem::create_directories(d.parent_path(), ec);
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    return error(dir + ": cannot create the sender state directory: " + std::strerror(errno));
  }
  SenderState s;
  s.path_ = dir + "/sender-" + std::to_string(key_id);
  if (sender != 0) {
    s.path_ += '-';  // not "-" + to_string(): GCC 12's false -Wrestrict at -O2 (bug 105329)
    s.path_ += std::to_string(sender);
    s.fixed_sender_ = true;
  }
  if (const Result<void> c = crypto_init(); !c) return c.error();
  LockedFile f(s.path_);
  if (f.fd() < 0) return error(s.path_ + ": cannot open the sender state: " + std::strerror(errno));
  const std::string text = read_all(f.fd());
  std::uint32_t id = 0;
  std::uint64_t counter = 0;
  if (text.empty()) {
    id = sender != 0 ? sender : 1U + randombytes_uniform(0x7fffffffU);
    if (!write_all(f.fd(), sender_text(id, 0))) {
      return error(s.path_ + ": cannot write the sender state: " + std::strerror(errno));
    }
  } else if (!parse_sender_file(text, id, counter)) {
    return error(s.path_ + ": not a sender state file (delete it: lqdg-cmd makes a new one, "
                           "under a new sender id)");
  }
  s.sender_ = id;
  return s;
}

Result<std::uint64_t> SenderState::next_counter() {
  LockedFile f(path_);
  if (f.fd() < 0) return error(path_ + ": cannot open the sender state: " + std::strerror(errno));
  return next_counter_locked(f.fd());
}

Result<std::uint64_t> SenderState::next_counter_locked(int fd) {
  std::uint32_t id = 0;
  std::uint64_t last = 0;
  if (!parse_sender_file(read_all(fd), id, last) || id != sender_) {
    return error(path_ + ": the sender state changed under us or is damaged");
  }
  const auto now = static_cast<std::uint64_t>(std::max<std::int64_t>(wall_clock_us(), 1));
  const std::uint64_t c = std::max(now, last + 1);
  if (!write_all(fd, sender_text(sender_, c))) {
    return error(path_ + ": cannot write the sender state: " + std::strerror(errno));
  }
  return c;
}

// ---- the link ------------------------------------------------------------------------------

OperatorLink::~OperatorLink() = default;

Result<std::unique_ptr<OperatorLink>> OperatorLink::open(const OperatorOptions& o) {
  if (const Result<void> c = crypto_init(); !c) return c.error();
  std::unique_ptr<OperatorLink> l(new OperatorLink());
  l->o_ = o;
  if (!o.insecure) {
    l->key_path_ = o.key_file.empty() ? default_operator_key_path() : o.key_file;
    if (l->key_path_.empty()) {
      return error("no key file: give --key-file PATH (or set HOME, for "
                   "~/.config/lqdg/command.key)");
    }
    Result<std::vector<CommandKey>> keys = load_key_file(l->key_path_);
    if (!keys) {
      std::string m = keys.message();
      if (m.find("no such file") != std::string::npos) {
        m += " (make one with `lqdg-cmd keygen`, or copy the board's /etc/lqdg/command.key "
             "here with mode 600)";
      }
      return error(m);
    }
    bool found = false;
    for (const CommandKey& k : *keys) {
      if (o.key_id == 0 || k.id == o.key_id) {
        l->key_ = k;
        found = true;
        break;
      }
    }
    if (!found) {
      std::string ids;
      for (const CommandKey& k : *keys) ids += (ids.empty() ? "" : ", ") + std::to_string(k.id);
      return error(l->key_path_ + ": has no key " + std::to_string(o.key_id) + " (it has " + ids +
                   ")");
    }
  }
  Result<SenderState> st =
      SenderState::open(o.state_dir.empty() ? default_state_dir() : o.state_dir, l->key_.id, o.sender);
  if (!st) return st.error();
  l->state_ = *st;
  if (const Result<void> u = LcmTelemetry::check_url(o.url); !u) return u.error();
  l->lcm_ = std::make_unique<lcm::LCM>(o.url);
  if (!l->lcm_->good()) return error("LCM cannot open '" + o.url + "'");
  l->channel_ = o.prefix + "COMMAND";
  l->ack_channel_ = o.prefix + "COMMAND_ACK";
  OperatorLink* self = l.get();
  lcm::Subscription* acks = l->lcm_->subscribeFunction(
      l->ack_channel_,
      +[](const lcm::ReceiveBuffer* rbuf, const std::string&, OperatorLink* me) { me->on_ack(rbuf); },
      self);
  // Answers to other operators' (or a forger's) commands share the channel: liblcm's default
  // of 30 waiting datagrams could drop ours behind them.
  if (acks == nullptr || acks->setQueueCapacity(1024) != 0) {
    return error("LCM cannot subscribe to " + l->ack_channel_);
  }
  if (o.telemetry) {
    l->lcm_->subscribeFunction(
        o.prefix + "TELEMETRY",
        +[](const lcm::ReceiveBuffer* rbuf, const std::string&, OperatorLink* me) {
          me->on_telemetry(rbuf);
        },
        self);
  }
  return l;
}

Result<std::uint64_t> OperatorLink::send(CommandFields body) {
  body.key_id = key_.id;
  body.sender = state_.sender();
  // The sender file stays locked until the datagram is out: counters leave this machine in
  // the order they were drawn, whichever lqdg-cmd draws them.
  const LockedFile lock(state_.path());
  if (lock.fd() < 0) {
    return error(state_.path() + ": cannot open the sender state: " + std::strerror(errno));
  }
  Result<std::uint64_t> c = state_.next_counter_locked(lock.fd());
  if (!c) return c.error();
  body.counter = *c;
  body.utime = wall_clock_us();
  const std::vector<std::uint8_t> bytes =
      encode_command(body, channel_, o_.insecure ? nullptr : &key_);
  if (lcm_->publish(channel_, bytes.data(), static_cast<unsigned>(bytes.size())) != 0) {
    return error("LCM publish on " + channel_ + " failed");
  }
  Pending p;
  p.sent_us = steady_us();
  pending_[body.counter] = p;
  last_bytes_ = bytes;
  // Forget what has waited for an answer for over a minute.
  for (auto it = pending_.begin(); it != pending_.end();) {
    it = p.sent_us - it->second.sent_us > 60'000'000 ? pending_.erase(it) : std::next(it);
  }
  while (finished_.size() > 256) finished_.erase(finished_.begin());
  return body.counter;
}

void OperatorLink::pump(int timeout_ms) {
  const std::int64_t end = steady_us() + static_cast<std::int64_t>(std::max(timeout_ms, 0)) * 1000;
  for (;;) {
    const std::int64_t left_ms = (end - steady_us()) / 1000;
    if (lcm_->handleTimeout(static_cast<int>(std::max<std::int64_t>(left_ms, 0))) <= 0) return;
    if (steady_us() >= end) return;
  }
}

void OperatorLink::on_ack(const lcm::ReceiveBuffer* rbuf) {
  WireAck w;
  if (!decode_ack(rbuf->data, rbuf->data_size, w)) return;
  if (w.a.key_id != key_.id || w.a.sender != state_.sender()) return;
  const auto it = pending_.find(w.a.counter);
  if (it == pending_.end()) return;
  Answer a;
  a.received = true;
  a.accepted = w.a.accepted;
  a.outcome = static_cast<CommandOutcome>(w.a.reason);
  a.name = printable(w.a.reason_name, 40);
  a.detail = printable(w.a.detail);
  a.state = static_cast<LoopState>(std::clamp<int>(w.a.state, 0, 3));
  a.rtt_s = static_cast<double>(steady_us() - it->second.sent_us) * 1e-6;
  a.authenticated =
      !o_.insecure && ack_mac_ok(w.a, ack_channel_, key_, w.mac.data(), w.mac_size);
  if (!(a.authenticated || o_.insecure)) {
    if (a.accepted) {
      ++bad_accepts_;  // an "accepted" anyone could have sent: ignored
    } else if (!it->second.unauth.received) {
      it->second.unauth = a;
    }
    return;
  }
  if (a.outcome == CommandOutcome::replay) {
    it->second.copy_seen = true;  // a resent copy; the first one's answer is the one
    return;
  }
  a.copy_seen = it->second.copy_seen;
  const std::uint64_t counter = it->first;
  pending_.erase(it);
  finished_[counter] = a;
  if (on_answer) on_answer(counter, a);
}

void OperatorLink::on_telemetry(const lcm::ReceiveBuffer* rbuf) {
  lqdg_lcm::telemetry_t t{};
  if (rbuf->data_size > 4096 || t.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
    return;
  }
  telemetry_.have = true;
  telemetry_.state = static_cast<LoopState>(std::clamp<int>(t.state, 0, 3));
  telemetry_.controller =
      static_cast<ControllerKind>(std::clamp<int>(t.controller, 0, kControllerKindCount - 1));
  for (std::size_t i = 0; i < 3; ++i) {
    telemetry_.angle[i] = t.angle[i];
    telemetry_.setpoint[i] = t.setpoint[i];
  }
}

Result<Answer> OperatorLink::request(CommandFields body, double timeout_s, double resend_s) {
  Result<std::uint64_t> c = send(body);
  if (!c) return c.error();
  // A disarm is resent as a new disarm (a new counter, signed again), not as a copy: disarms are
  // idempotent (a second one is answered `already_disarmed` or `still_failsafe`, accepted), and
  // a copy could only ever be answered `replay` once the first one's answer is lost, which is
  // what a flood does to it. Anything else is resent as the same bytes, which can never act
  // twice.
  const bool fresh_resends = body.request == static_cast<std::int8_t>(Request::disarm);
  std::vector<std::uint64_t> counters{*c};
  const std::vector<std::uint8_t> bytes = last_bytes_;
  const std::int64_t start = steady_us();
  const std::int64_t deadline = start + static_cast<std::int64_t>(timeout_s * 1e6);
  const std::int64_t resend_us = resend_s > 0 ? static_cast<std::int64_t>(resend_s * 1e6) : 0;
  std::int64_t next_resend = resend_us > 0 ? start + resend_us : deadline;
  const auto forget = [this, &counters](std::uint64_t keep) {
    for (std::uint64_t k : counters) {
      if (k == keep) continue;
      pending_.erase(k);
      finished_.erase(k);
    }
  };
  for (;;) {
    for (std::uint64_t k : counters) {
      const auto done = finished_.find(k);
      if (done != finished_.end()) {
        Answer a = done->second;
        finished_.erase(done);
        forget(k);
        return a;
      }
    }
    const std::int64_t now = steady_us();
    if (now >= deadline) break;
    if (now >= next_resend) {
      if (fresh_resends) {
        if (Result<std::uint64_t> again = send(body); again) counters.push_back(*again);
      } else {
        (void)lcm_->publish(channel_, bytes.data(), static_cast<unsigned>(bytes.size()));
      }
      next_resend = now + resend_us;
    }
    pump(static_cast<int>(std::max<std::int64_t>(1, (std::min(deadline, next_resend) - now) / 1000)));
  }
  Answer a;
  for (std::uint64_t k : counters) {
    const auto it = pending_.find(k);
    if (it == pending_.end()) continue;
    if (it->second.unauth.received && !a.received) a = it->second.unauth;
    a.copy_seen = a.copy_seen || it->second.copy_seen;
  }
  forget(0);
  return a;
}

std::string answer_text(const Answer& a) {
  if (!a.received) {
    return a.copy_seen ? "no answer to the command (the firmware saw a resent copy, so it got "
                         "it; its answer was lost)"
                       : "no answer (is lqdg-fw running, on this --lcm-url and --prefix?)";
  }
  std::string s = a.accepted ? "accepted: " : "refused: ";
  s += a.name;
  if (!a.detail.empty()) s += ": " + a.detail;
  s += std::string(" (") + to_string(a.state) + ")";
  if (!a.authenticated && !a.accepted) s += " [unauthenticated answer: anyone could have sent it]";
  return s;
}

int answer_exit(const Answer& a) {
  if (!a.received) return kExitNoAnswer;
  return a.accepted ? kExitAccepted : kExitRefused;
}

// ---- hold ----------------------------------------------------------------------------------

int run_hold(OperatorLink& link, const HoldOptions& o, const std::atomic<bool>& stop,
             std::FILE* out) {
  const std::int64_t period = static_cast<std::int64_t>(1e6 / o.rate_hz);
  const std::int64_t t0 = steady_us();
  std::int64_t next = t0, next_status = t0 + static_cast<std::int64_t>(o.status_period_s * 1e6);
  std::uint64_t sent = 0, ok = 0, refused = 0, arm_counter = 0;
  bool arm_sent = false;
  double rtt_ms = 0.0;
  LoopState state = LoopState::disarmed;
  bool have_state = false;
  std::array<bool, kOutcomeSlots> told{};
  link.on_answer = [&](std::uint64_t counter, const Answer& a) {
    state = a.state;
    have_state = true;
    rtt_ms = a.rtt_s * 1e3;
    if (arm_sent && counter == arm_counter) {
      std::fprintf(out, "lqdg-cmd hold: arm: %s\n", answer_text(a).c_str());
      return;
    }
    if (a.accepted) {
      ++ok;
      return;
    }
    ++refused;
    const int slot = outcome_slot(a.outcome);
    if (slot >= 0 && !told[static_cast<std::size_t>(slot)]) {
      told[static_cast<std::size_t>(slot)] = true;
      std::fprintf(out, "lqdg-cmd hold: heartbeat %s\n", answer_text(a).c_str());
    }
  };
  CommandFields heartbeat;  // request none, controller -1, no setpoint
  // The excitation: from the first answer that reports ARMED until the last one ends.
  double excite_end_s = 0.0;
  for (const Excitation& e : o.excite) excite_end_s = std::max(excite_end_s, e.t_s + e.duration_s);
  enum class Excite : std::uint8_t { waiting, running, done };
  Excite excite = o.excite.empty() ? Excite::done : Excite::waiting;
  std::int64_t excite_t0 = 0;
  int rc = kExitAccepted;
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = steady_us();
    if (o.duration_s > 0 && now - t0 >= static_cast<std::int64_t>(o.duration_s * 1e6)) break;
    if (excite == Excite::waiting && have_state && state == LoopState::armed) {
      excite = Excite::running;
      excite_t0 = now;
      std::fprintf(out, "lqdg-cmd hold: ARMED: excitation starts (%zu axes, %.1f s)\n",
                   o.excite.size(), excite_end_s);
    }
    if (excite == Excite::running && have_state && state != LoopState::armed) {
      excite = Excite::done;
      std::fprintf(out, "lqdg-cmd hold: the loop left ARMED (%s): excitation stopped\n",
                   to_string(state));
    }
    if (now >= next) {
      CommandFields body = heartbeat;
      if (excite == Excite::running) {
        const double t = static_cast<double>(now - excite_t0) * 1e-6;
        body.set_setpoint = 1;
        for (const Excitation& e : o.excite) {
          body.setpoint[static_cast<std::size_t>(e.axis)] =
              excitation_at(e, o.excite_seed, t) * kRadPerDeg;
        }
        if (t >= excite_end_s) {  // this one is level: the excitation is over
          body.setpoint = {};
          excite = Excite::done;
          std::fprintf(out, "lqdg-cmd hold: excitation done after %.1f s; holding level\n", t);
        }
      }
      const Result<std::uint64_t> c = link.send(body);
      if (!c) {
        std::fprintf(out, "lqdg-cmd hold: %s\n", c.message().c_str());
        rc = kExitNoAnswer;
        break;
      }
      ++sent;
      next += period;
      if (next < now) next = now + period;  // late: no burst
    }
    if (o.arm && !arm_sent && ok >= 2) {
      CommandFields arm;
      arm.request = static_cast<std::int8_t>(Request::arm);
      const Result<std::uint64_t> c = link.send(arm);
      if (c) arm_counter = *c;
      arm_sent = true;
    }
    if (o.status_period_s > 0 && now >= next_status) {
      next_status = now + static_cast<std::int64_t>(o.status_period_s * 1e6);
      std::fprintf(out,
                   "lqdg-cmd hold: %7.1f s  %-8s heartbeats %llu sent, %llu accepted, %llu "
                   "refused  rtt %.1f ms\n",
                   static_cast<double>(now - t0) * 1e-6, have_state ? to_string(state) : "?",
                   static_cast<unsigned long long>(sent), static_cast<unsigned long long>(ok),
                   static_cast<unsigned long long>(refused), rtt_ms);
      std::fflush(out);
    }
    link.pump(static_cast<int>(std::clamp<std::int64_t>((next - steady_us()) / 1000, 0, 20)));
  }
  link.on_answer = nullptr;
  if (rc != kExitAccepted) return rc;
  CommandFields disarm;
  disarm.request = static_cast<std::int8_t>(Request::disarm);
  const Result<Answer> d = link.request(disarm, o.timeout_s, 0.2);
  if (!d) {
    std::fprintf(out, "lqdg-cmd hold: disarm: %s\n", d.message().c_str());
    return kExitNoAnswer;
  }
  std::fprintf(out, "lqdg-cmd hold: stopped after %llu heartbeats; disarm: %s\n",
               static_cast<unsigned long long>(sent), answer_text(*d).c_str());
  return answer_exit(*d);
}

// ---- console -------------------------------------------------------------------------------

const char* console_keys_help() {
  return "keys: a arm | space or x disarm | r reset | arrows or j/l roll, i/k pitch | u/o yaw "
         "| 0 level | 1 lqdg, 2 lqir, 3 lqr, 4 none | q, Ctrl-C or Ctrl-D quit (disarms first)";
}

namespace {

/// Puts a terminal in raw mode (no echo, no line buffering; Ctrl-C still signals) and back.
class RawTerminal {
 public:
  explicit RawTerminal(int fd) : fd_(fd) {
    if (::isatty(fd) == 0 || ::tcgetattr(fd, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = ::tcsetattr(fd, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) (void)::tcsetattr(fd_, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

 private:
  int fd_;
  termios saved_{};
  bool active_ = false;
};

}  // namespace

int run_console(OperatorLink& link, const ConsoleOptions& o, const std::atomic<bool>& stop,
                int in_fd, std::FILE* out) {
  const RawTerminal raw(in_fd);
  const bool tty_out = ::isatty(::fileno(out)) != 0;
  const std::int64_t period = static_cast<std::int64_t>(1e6 / o.rate_hz);
  std::int64_t next_hb = steady_us(), next_draw = 0;
  std::array<double, 3> sp{};  // deg
  bool sp_from_telemetry = false;
  std::string last = "ready";
  std::map<std::uint64_t, std::string> what;  // counter -> what it was, for the answer line
  double rtt_ms = 0.0;
  std::uint64_t hb_refused = 0;
  link.on_answer = [&](std::uint64_t counter, const Answer& a) {
    rtt_ms = a.rtt_s * 1e3;
    const auto it = what.find(counter);
    if (it == what.end()) {
      if (!a.accepted) ++hb_refused;
      return;  // a heartbeat
    }
    last = it->second + " " + answer_text(a);
    what.erase(it);
    if (!tty_out) std::fprintf(out, "lqdg-cmd console: %s\n", last.c_str());
  };
  const auto send = [&](CommandFields f, const std::string& label) {
    const Result<std::uint64_t> c = link.send(f);
    if (!c) {
      last = label + ": " + c.message();
    } else {
      what[*c] = label;
      last = label + " sent";
    }
    while (what.size() > 64) what.erase(what.begin());
  };
  const auto send_setpoint = [&]() {
    CommandFields f;
    f.set_setpoint = 1;
    for (std::size_t i = 0; i < 3; ++i) f.setpoint[i] = sp[i] * kRadPerDeg;
    send(f, format("setpoint roll:%g pitch:%g yaw:%g", sp[0], sp[1], sp[2]));
  };
  const auto request = [&](Request r) {
    CommandFields f;
    f.request = static_cast<std::int8_t>(r);
    send(f, to_string(r));
  };
  if (!tty_out) std::fprintf(out, "lqdg-cmd console: %s\n", console_keys_help());
  else std::fprintf(out, "%s\n", console_keys_help());
  bool quit = false;
  std::string esc;  // a pending escape sequence
  while (!quit && !stop.load(std::memory_order_relaxed)) {
    const std::int64_t now = steady_us();
    if (now >= next_hb) {
      (void)link.send(CommandFields{});
      next_hb = std::max(next_hb + period, now);
    }
    if (!sp_from_telemetry && link.telemetry().have) {
      for (std::size_t i = 0; i < 3; ++i) sp[i] = link.telemetry().setpoint[i] * kDegPerRad;
      sp_from_telemetry = true;
    }
    pollfd p{in_fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, 0);
    if (ready > 0) {
      char buf[64];
      const ssize_t n = ::read(in_fd, buf, sizeof buf);
      if (n == 0) quit = true;  // end of input
      for (ssize_t i = 0; i < n && !quit; ++i) {
        const char c = buf[i];
        if (!esc.empty() || c == '\x1b') {
          esc += c;
          if (esc.size() < 3) continue;
          const char k = esc[2];
          esc.clear();
          if (k == 'A') { sp[1] += o.step_deg; send_setpoint(); }
          else if (k == 'B') { sp[1] -= o.step_deg; send_setpoint(); }
          else if (k == 'C') { sp[0] += o.step_deg; send_setpoint(); }
          else if (k == 'D') { sp[0] -= o.step_deg; send_setpoint(); }
          continue;
        }
        switch (c) {
          case 'a': request(Request::arm); break;
          case ' ':
          case 'x': request(Request::disarm); break;
          case 'r': request(Request::reset); break;
          case 'i': sp[1] += o.step_deg; send_setpoint(); break;
          case 'k': sp[1] -= o.step_deg; send_setpoint(); break;
          case 'l': sp[0] += o.step_deg; send_setpoint(); break;
          case 'j': sp[0] -= o.step_deg; send_setpoint(); break;
          case 'o': sp[2] += 5 * o.step_deg; send_setpoint(); break;
          case 'u': sp[2] -= 5 * o.step_deg; send_setpoint(); break;
          case '0': sp = {}; send_setpoint(); break;
          case '1': case '2': case '3': case '4': {
            CommandFields f;
            f.controller = static_cast<std::int8_t>(c - '1');
            send(f, std::string("controller ") + to_string(static_cast<ControllerKind>(c - '1')));
            break;
          }
          case 'q':
          case '\x04': quit = true; break;
          default: break;
        }
      }
    } else if (ready < 0 && errno != EINTR) {
      quit = true;
    }
    if (now >= next_draw && tty_out) {
      next_draw = now + 100'000;
      const TelemetryView& t = link.telemetry();
      std::fprintf(out,
                   "\r\x1b[K%-8s %-4s roll %+6.1f/%+5.1f pitch %+6.1f/%+5.1f yaw %+6.1f/%+6.1f "
                   "deg | rtt %.1f ms%s | %s",
                   t.have ? to_string(t.state) : "?", t.have ? to_string(t.controller) : "?",
                   t.angle[0] * kDegPerRad, sp[0], t.angle[1] * kDegPerRad, sp[1],
                   t.angle[2] * kDegPerRad, sp[2], rtt_ms,
                   hb_refused > 0 ? " HEARTBEATS REFUSED" : "", last.c_str());
      std::fflush(out);
    }
    link.pump(static_cast<int>(std::clamp<std::int64_t>((next_hb - steady_us()) / 1000, 0, 20)));
  }
  link.on_answer = nullptr;
  if (tty_out) std::fprintf(out, "\n");
  CommandFields disarm;
  disarm.request = static_cast<std::int8_t>(Request::disarm);
  const Result<Answer> d = link.request(disarm, o.timeout_s, 0.2);
  if (!d) {
    std::fprintf(out, "lqdg-cmd console: disarm: %s\n", d.message().c_str());
    return kExitNoAnswer;
  }
  std::fprintf(out, "lqdg-cmd console: disarm: %s\n", answer_text(*d).c_str());
  return answer_exit(*d);
}

}  // namespace lqdg::host
