// Operator commands over LCM: the firmware's command reader (command_lcm.hpp).
#include "lqdg/host/command_lcm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "lqdg/base/spsc_queue.hpp"
#include "lqdg_lcm/event_t.hpp"
#include "lqdg/host/lcm_url.hpp"
#include "lqdg/host/telemetry_lcm.hpp"  // check_url
#include "lqdg/host/text_file.hpp"
#include "lqdg/host/text_format.hpp"

namespace lqdg::host {

std::int64_t wall_clock_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

std::size_t kernel_rmem_max() {
  const int fd = ::open("/proc/sys/net/core/rmem_max", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  char buf[32] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  std::size_t v = 0;
  if (n <= 0 || std::from_chars(buf, buf + n, v).ec != std::errc{}) return 0;
  return v;
}

CommandOutcome request_outcome(Request r, const LoopEvent& ev, LoopState state) {
  switch (r) {
    case Request::none:
      return CommandOutcome::applied;
    case Request::disarm:
      if (ev.kind == LoopEvent::Kind::transition && ev.reason == Reason::disarm_command) {
        return loop_outcome(Reason::disarm_command);
      }
      return state == LoopState::failsafe ? CommandOutcome::still_failsafe
                                          : CommandOutcome::already_disarmed;
    case Request::arm:
    case Request::reset: {
      const Reason done = r == Request::arm ? Reason::arm_command : Reason::reset_command;
      if (ev.kind == LoopEvent::Kind::transition && ev.reason == done) return loop_outcome(done);
      // A refusal names its reason; a failsafe in the same step names the fault.
      if (ev.kind != LoopEvent::Kind::none) return loop_outcome(ev.reason);
      return CommandOutcome::superseded;
    }
  }
  return CommandOutcome::superseded;
}

std::string counters_json(const LcmCommandCounters& c) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::string s = format("{\"received\": %llu, \"accepted\": %llu, \"refused\": %llu, ",
                         u(c.received), u(c.accepted), u(c.refused));
  s += "\"refused_by_reason\": {";
  bool first = true;
  for (int i = 0; i < kOutcomeSlots; ++i) {
    const CommandOutcome o = outcome_of_slot(i);
    const std::uint64_t n = c.by_outcome[static_cast<std::size_t>(i)];
    if (n == 0 || accepted(o)) continue;
    appendf(s, "%s\"%s\": %llu", first ? "" : ", ", to_string(o), u(n));
    first = false;
  }
  s += "}, \"accepted_by_kind\": {";
  first = true;
  for (int i = 0; i < kCommandKindCount; ++i) {
    const std::uint64_t n = c.accepted_by_kind[static_cast<std::size_t>(i)];
    if (n == 0) continue;
    appendf(s, "%s\"%s\": %llu", first ? "" : ", ", to_string(static_cast<CommandKind>(i)), u(n));
    first = false;
  }
  appendf(s,
          "}, \"answers_sent\": %llu, \"answers_suppressed\": %llu, \"answers_lost\": %llu, "
          "\"refusal_events\": %llu, \"counter_writes\": %llu, \"counter_write_errors\": %llu}",
          u(c.answers_sent), u(c.answers_suppressed), u(c.answers_lost), u(c.refusal_events),
          u(c.counter_writes), u(c.counter_write_errors));
  return s;
}

namespace {

/// At most `rate` a second, in bursts of up to `rate` (at least 1).
class TokenBucket {
 public:
  explicit TokenBucket(double rate) : rate_(rate), tokens_(std::max(rate, 1.0)) {}
  bool take(std::int64_t now_us) {
    if (last_us_ != 0 && now_us > last_us_) {
      tokens_ = std::min(std::max(rate_, 1.0),
                         tokens_ + rate_ * static_cast<double>(now_us - last_us_) * 1e-6);
    }
    last_us_ = now_us;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double rate_;
  double tokens_;
  std::int64_t last_us_ = 0;
};

std::int64_t steady_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// Writes `text` to `path` whole or not at all: a temporary file, fsync, rename, fsync of
/// the directory.
Result<void> write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) return error(path + ": cannot write the command counter file: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int e = errno;
      ::close(fd);
      return error(path + ": cannot write the command counter file: " + std::strerror(e));
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    return error(path + ": cannot sync the command counter file: " + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    return error(path + ": cannot replace the command counter file: " + std::strerror(errno));
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return ok();
}

struct Queued {
  std::uint64_t seq = 0;  ///< order of arrival (the LCM thread's count)
  std::uint32_t key_id = 0, sender = 0;
  std::uint64_t counter = 0;
  bool key_known = false;
  std::uint8_t key_index = 0;
  CommandUpdate update{};
};

struct LoopAnswer {
  Queued cmd{};
  CommandOutcome outcome = CommandOutcome::applied;
  LoopState state = LoopState::disarmed;
};

}  // namespace

struct LcmCommands::Impl {
  explicit Impl(CommandReaderOptions o)
      : opt(std::move(o)), verifier(opt.verifier), budget(opt.max_rate_hz),
        unauth_answers(opt.refusal_answers_per_s), auth_answers(opt.refusal_answers_per_s * 2.5) {}

  CommandReaderOptions opt;
  std::string url;  ///< opt.url with the receive buffer asked for
  std::string ack_channel, event_channel;
  lqdg_lcm::event_t event{};  // LCM thread only
  CommandVerifier verifier;  // LCM thread only
  TokenBucket budget, unauth_answers, auth_answers;  // LCM thread only
  std::uint64_t seq = 0;     // LCM thread only

  SpscQueue<Queued, 64> to_loop;
  SpscQueue<Queued, 16> disarms;
  std::atomic<std::uint64_t> disarm_seq{0};  ///< the newest disarm waiting for the loop
  SpscQueue<LoopAnswer, 256> answers;
  std::atomic<std::uint8_t> state{static_cast<std::uint8_t>(LoopState::disarmed)};

  // loop thread only: what this step took
  std::array<Queued, 2 * kMaxPerStep> taken{};
  int n_taken = 0;

  std::unique_ptr<lcm::LCM> lcm;
  std::thread thread;
  std::atomic<bool> stop{false};

  // counters (written by the LCM thread, read by anyone)
  std::atomic<std::uint64_t> received{0}, n_accepted{0}, n_refused{0}, answers_sent{0},
      answers_suppressed{0}, answers_lost{0}, events_sent{0};
  std::array<std::atomic<std::uint64_t>, kOutcomeSlots> by_outcome{};
  std::array<std::atomic<std::uint64_t>, kCommandKindCount> by_kind{};

  // the state file writer
  std::thread writer;
  std::mutex wmutex;
  std::condition_variable wcv;
  std::string wtext;
  bool wpending = false;
  bool wstop = false;
  std::uint64_t writes = 0, write_errors = 0;  // under wmutex
  std::string write_error;                     // under wmutex

  void count(CommandOutcome o, const CommandUpdate* u) {
    const int slot = outcome_slot(o);
    if (slot >= 0) by_outcome[static_cast<std::size_t>(slot)].fetch_add(1, std::memory_order_relaxed);
    if (accepted(o)) {
      n_accepted.fetch_add(1, std::memory_order_relaxed);
      if (u != nullptr) {
        by_kind[static_cast<std::size_t>(kind_of(*u))].fetch_add(1, std::memory_order_relaxed);
      }
    } else {
      n_refused.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void publish_answer(std::uint32_t key_id, std::uint32_t sender, std::uint64_t counter,
                      bool key_known, std::size_t key_index, CommandOutcome o, LoopState st,
                      const std::string& detail) {
    AckFields a;
    a.t_us = wall_clock_us();
    a.key_id = key_id;
    a.sender = sender;
    a.counter = counter;
    a.accepted = accepted(o);
    a.reason = static_cast<std::int16_t>(o);
    a.state = static_cast<std::int8_t>(st);
    a.reason_name = to_string(o);
    a.detail = detail.size() > 200 ? detail.substr(0, 200) : detail;
    const std::vector<CommandKey>& keys = verifier.settings().keys;
    const CommandKey* key = key_known && key_index < keys.size() ? &keys[key_index] : nullptr;
    const std::vector<std::uint8_t> bytes = encode_ack(a, ack_channel, key);
    if (lcm->publish(ack_channel, bytes.data(), static_cast<unsigned>(bytes.size())) == 0) {
      answers_sent.fetch_add(1, std::memory_order_relaxed);
    } else {
      answers_lost.fetch_add(1, std::memory_order_relaxed);
    }
  }

  /// A refusal at the boundary on <prefix>EVENT too (event_t kind 3, command_refusal), so
  /// lcm-spy and a log of LQDG_EVENT show it beside the loop's own refusals. Only the answered
  /// ones: a flood's suppressed refusals are counted, not published.
  void publish_refusal_event(CommandOutcome o, LoopState st) {
    lqdg_lcm::event_t& e = event;
    e.t_us = steady_us();
    e.step = -1;
    e.kind = kCommandRefusalKind;
    e.from_state = static_cast<std::int8_t>(st);
    e.to_state = e.from_state;
    e.reason = static_cast<std::int8_t>(o);
    e.kind_name = "command_refusal";
    e.from_name = to_string(st);
    e.to_name = e.from_name;
    e.reason_name = to_string(o);
    if (lcm->publish(event_channel, &e) == 0) {
      events_sent.fetch_add(1, std::memory_order_relaxed);
    } else {
      answers_lost.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void on_message(const lcm::ReceiveBuffer* rbuf) {
    // Counted once the datagram is dealt with (refused and answered, or handed to the loop),
    // on every return: a reader of the counters who saw `received` reach n knows the first n
    // datagrams are where the loop's next step finds them, not still being checked.
    struct CountOnReturn {
      std::atomic<std::uint64_t>& n;
      ~CountOnReturn() { n.fetch_add(1, std::memory_order_release); }
    } counted{received};
    // A flood's garbage, unsigned datagrams and unknown keys are refused here in a few
    // comparisons, without a decode, a string or the rate budget; only the few that will be
    // answered go through the full check (for the answer's detail).
    const CommandOutcome quick = verifier.quick_refusal(rbuf->data, rbuf->data_size);
    bool answer_taken = false;
    if (quick != CommandOutcome::applied) {
      if (!unauth_answers.take(steady_us())) {
        count(quick, nullptr);
        answers_suppressed.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      answer_taken = true;
    }
    const std::int64_t now = wall_clock_us();
    const bool within = answer_taken || budget.take(steady_us());
    Verdict v = verifier.check(rbuf->data, rbuf->data_size, now, within);
    const auto st = static_cast<LoopState>(state.load(std::memory_order_relaxed));
    if (verifier.take_dirty()) post_counters();
    if (!v.ok()) {
      count(v.outcome, nullptr);
      TokenBucket& answers_budget = unauthenticated_refusal(v.outcome) ? unauth_answers : auth_answers;
      if (!answer_taken && !answers_budget.take(steady_us())) {
        answers_suppressed.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      // Only a refusal of a command whose MAC was right is answered under its key: an
      // answer to a forgery must not carry the key's authority.
      const bool sign = v.key_known && !unauthenticated_refusal(v.outcome);
      publish_answer(v.cmd.f.key_id, v.cmd.f.sender, v.cmd.f.counter, sign, v.key_index,
                     v.outcome, st, v.detail);
      publish_refusal_event(v.outcome, st);
      return;
    }
    Queued q;
    q.seq = ++seq;
    q.key_id = v.cmd.f.key_id;
    q.sender = v.cmd.f.sender;
    q.counter = v.cmd.f.counter;
    q.key_known = v.key_known;
    q.key_index = static_cast<std::uint8_t>(v.key_index);
    q.update = v.update;
    if (q.update.request == Request::disarm) {
      // The latch is what makes the loop disarm; the queue only carries the answer's ids.
      if (!disarms.try_push(q)) answers_lost.fetch_add(1, std::memory_order_relaxed);
      disarm_seq.store(q.seq, std::memory_order_release);
      return;
    }
    if (!to_loop.try_push(q)) {
      count(CommandOutcome::queue_full, nullptr);
      publish_answer(q.key_id, q.sender, q.counter, q.key_known, q.key_index,
                     CommandOutcome::queue_full, st, "the loop has 64 commands waiting");
      publish_refusal_event(CommandOutcome::queue_full, st);
    }
  }

  void drain_answers() {
    LoopAnswer a;
    while (answers.try_pop(a)) {
      count(a.outcome, &a.cmd.update);
      std::string detail;
      if (a.outcome == CommandOutcome::superseded) {
        detail = "a disarm received after it came first";
      } else if (a.outcome == CommandOutcome::still_failsafe) {
        detail = "the rotors are stopped; FAILSAFE stays until `lqdg-cmd reset` (rig at rest)";
      } else if (a.outcome == loop_outcome(Reason::operator_lost) &&
                 a.cmd.update.request == Request::arm) {
        detail = "no operator heartbeat before the arm: keep `lqdg-cmd hold` running";
      }
      publish_answer(a.cmd.key_id, a.cmd.sender, a.cmd.counter, a.cmd.key_known,
                     a.cmd.key_index, a.outcome, a.state, detail);
    }
  }

  void post_counters() {
    if (opt.counter_file.empty()) return;
    std::lock_guard<std::mutex> lock(wmutex);
    wtext = verifier.guard().to_text();
    wpending = true;
    wcv.notify_one();
  }

  void writer_body() {
    std::unique_lock<std::mutex> lock(wmutex);
    for (;;) {
      wcv.wait(lock, [this] { return wpending || wstop; });
      if (wpending) {
        const std::string text = wtext;
        wpending = false;
        lock.unlock();
        const Result<void> r = write_atomically(opt.counter_file, text);
        lock.lock();
        ++writes;
        if (!r) {
          ++write_errors;
          write_error = r.message();
        }
        if (wstop) continue;  // write what is pending, then end
        // At most one write a second: wait out the rest of it (a stop ends the wait).
        wcv.wait_for(lock, std::chrono::seconds(1), [this] { return wstop; });
      } else if (wstop) {
        return;
      }
    }
  }
};

LcmCommands::LcmCommands() = default;

Result<std::unique_ptr<LcmCommands>> LcmCommands::open(CommandReaderOptions o) {
  if (const Result<void> u = LcmTelemetry::check_url(o.url); !u) return u.error();
  if (const Result<void> c = crypto_init(); !c) return c.error();
  o.verifier.channel = o.prefix + "COMMAND";
  // The replay guard's memory: a missing file is a first start; anything else must be read
  // or refused (a silently empty guard would let yesterday's captures through).
  ReplayGuard loaded;
  if (!o.counter_file.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(o.counter_file, ec)) {
      Result<std::string> text = read_text_file(o.counter_file, "command counter file", 64 * 1024);
      if (!text) return error(std::string(kBadCounterFile) + text.message());
      if (Result<void> r = loaded.from_text(*text, o.counter_file); !r) {
        return error(std::string(kBadCounterFile) + r.message() +
                     " (delete it only if the board's clock is right: then the time window "
                     "still refuses old commands)");
      }
    }
    if (Result<void> w = write_atomically(o.counter_file, loaded.to_text()); !w) {
      return error(w.message() + " (replay protection across restarts needs it: give "
                                 "--counter-file a writable path)");
    }
  }
  std::unique_ptr<LcmCommands> c(new LcmCommands());
  c->channel_ = o.verifier.channel;
  c->ack_channel_ = o.prefix + "COMMAND_ACK";
  c->impl_ = std::make_unique<Impl>(std::move(o));
  Impl* impl = c->impl_.get();
  impl->ack_channel = c->ack_channel_;
  impl->event_channel = impl->opt.prefix + "EVENT";
  impl->verifier.guard() = loaded;
  // A larger kernel queue in front of liblcm's: under a flood the reader cannot keep up with,
  // the kernel drops the excess here (by bytes), and the operator's resent disarm finds room.
  // Asked only up to net.core.rmem_max (docs/security.md, "Floods": the board sets it).
  const std::size_t rmem_max = kernel_rmem_max();
  impl->url = with_recv_buf_size(impl->opt.url, std::min(LcmCommands::kRecvBufBytes, rmem_max));
  impl->lcm = std::make_unique<lcm::LCM>(impl->url);
  if (!impl->lcm->good()) return error("LCM cannot open '" + impl->opt.url + "' for commands");
  lcm::Subscription* sub = impl->lcm->subscribeFunction(
      c->channel_,
      +[](const lcm::ReceiveBuffer* rbuf, const std::string&, Impl* self) {
        self->on_message(rbuf);
      },
      impl);
  // liblcm keeps at most 30 datagrams per subscription waiting for handle() and silently drops
  // the newest beyond that: a burst of 31 would lose a disarm in liblcm, before the verifier
  // could count it. kLcmQueueCapacity datagrams of at most 64 KiB is the reader's user-space
  // backlog (32 MiB at worst), and the reader empties it far faster than a LAN fills it: most
  // of a flood is refused by quick_refusal() without a decode, the rate budget refuses the
  // rest unchecked. Messages liblcm reassembles from fragments are the exception (docs/
  // security.md, "Floods").
  if (sub == nullptr || sub->setQueueCapacity(LcmCommands::kLcmQueueCapacity) != 0) {
    return error("LCM cannot subscribe to " + c->channel_);
  }
  if (!impl->opt.counter_file.empty()) impl->writer = std::thread([impl] { impl->writer_body(); });
  impl->thread = std::thread([impl] {
    while (!impl->stop.load(std::memory_order_relaxed)) {
      (void)impl->lcm->handleTimeout(5);
      impl->drain_answers();
    }
    impl->drain_answers();
  });
  return c;
}

LcmCommands::~LcmCommands() { stop(); }

void LcmCommands::stop() {
  if (!impl_) return;
  if (impl_->thread.joinable()) {
    impl_->stop.store(true, std::memory_order_relaxed);
    impl_->thread.join();
  }
  if (impl_->writer.joinable()) {
    {
      std::lock_guard<std::mutex> lock(impl_->wmutex);
      if (!impl_->opt.counter_file.empty()) {
        impl_->wtext = impl_->verifier.guard().to_text();
        impl_->wpending = true;
      }
      impl_->wstop = true;
    }
    impl_->wcv.notify_one();
    impl_->writer.join();
  }
}

bool LcmCommands::insecure() const { return impl_->opt.verifier.insecure; }
std::size_t LcmCommands::key_count() const { return impl_->opt.verifier.keys.size(); }
const std::string& LcmCommands::subscribed_url() const { return impl_->url; }

int LcmCommands::poll(OperatorCommand<double>& cmd) {
  Impl& m = *impl_;
  cmd.request = Request::none;
  cmd.heartbeat = false;
  m.n_taken = 0;
  const std::uint64_t disarm = m.disarm_seq.exchange(0, std::memory_order_acquire);
  if (disarm != 0) {
    cmd.request = Request::disarm;
    cmd.heartbeat = true;
    Queued q;
    while (m.n_taken < kMaxPerStep && m.disarms.try_pop(q)) {
      m.taken[static_cast<std::size_t>(m.n_taken++)] = q;
    }
  }
  for (int i = 0; i < kMaxPerStep; ++i) {
    const Queued* f = m.to_loop.front();
    if (f == nullptr) break;
    const Queued q = *f;
    if (q.update.request != Request::none) {
      if (cmd.request != Request::none) {
        if (disarm != 0 && q.seq < disarm) {
          // Received before this step's disarm: the disarm wins, the request is answered.
          m.to_loop.pop();
          LoopAnswer a{q, CommandOutcome::superseded,
                       static_cast<LoopState>(m.state.load(std::memory_order_relaxed))};
          (void)m.answers.try_push(a);
          continue;
        }
        break;  // one request per step: it waits for the next
      }
      cmd.request = q.update.request;
    }
    if (q.update.set_controller) cmd.controller = q.update.controller;
    if (q.update.set_setpoint) cmd.setpoint = q.update.setpoint;
    cmd.heartbeat = true;
    m.to_loop.pop();
    m.taken[static_cast<std::size_t>(m.n_taken++)] = q;
  }
  return m.n_taken;
}

void LcmCommands::report(const LoopEvent& event, LoopState state) {
  Impl& m = *impl_;
  m.state.store(static_cast<std::uint8_t>(state), std::memory_order_relaxed);
  for (int i = 0; i < m.n_taken; ++i) {
    const Queued& q = m.taken[static_cast<std::size_t>(i)];
    LoopAnswer a{q, request_outcome(q.update.request, event, state), state};
    if (!m.answers.try_push(a)) m.answers_lost.fetch_add(1, std::memory_order_relaxed);
  }
  m.n_taken = 0;
}

LcmCommandCounters LcmCommands::counters() const {
  Impl& m = *impl_;
  LcmCommandCounters c;
  c.received = m.received.load(std::memory_order_acquire);
  c.accepted = m.n_accepted.load(std::memory_order_relaxed);
  c.refused = m.n_refused.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < c.by_outcome.size(); ++i) {
    c.by_outcome[i] = m.by_outcome[i].load(std::memory_order_relaxed);
  }
  for (std::size_t i = 0; i < c.accepted_by_kind.size(); ++i) {
    c.accepted_by_kind[i] = m.by_kind[i].load(std::memory_order_relaxed);
  }
  c.answers_sent = m.answers_sent.load(std::memory_order_relaxed);
  c.answers_suppressed = m.answers_suppressed.load(std::memory_order_relaxed);
  c.answers_lost = m.answers_lost.load(std::memory_order_relaxed);
  c.refusal_events = m.events_sent.load(std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(m.wmutex);
    c.counter_writes = m.writes;
    c.counter_write_errors = m.write_errors;
    c.counter_error = m.write_error;
  }
  return c;
}

}  // namespace lqdg::host
