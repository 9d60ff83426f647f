// Real-time set-up (rt.hpp).
#include "lqdg/host/rt.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "lqdg/host/socketcan.hpp"  // monotonic_us

namespace {

std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void lqdg_on_stop_signal(int) { g_stop_requested.store(true); }

}  // namespace

namespace lqdg::host {

const std::atomic<bool>& stop_on_signals() {
  static const bool installed = [] {
    struct sigaction sa {};
    sa.sa_handler = lqdg_on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    return true;
  }();
  (void)installed;
  return g_stop_requested;
}


namespace {

/// Touches `bytes` of stack so the pages are resident before the loop needs them.
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  volatile unsigned char buf[256 * 1024];
  for (std::size_t i = 0; i < bytes && i < sizeof buf; i += 4096) buf[i] = 0;
}

std::string why(int err) { return std::strerror(err); }

}  // namespace

std::vector<std::string> apply_realtime(const RtOptions& o) {
  std::vector<std::string> warnings;
  if (o.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      const int e = errno;
      warnings.push_back("mlockall: " + why(e) +
                         ": memory may be paged out under pressure (run as root, give "
                         "CAP_IPC_LOCK, or raise `ulimit -l`)");
    }
    prefault_stack(256 * 1024);
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(o.cpu), &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set); e != 0) {
      warnings.push_back("CPU affinity " + std::to_string(o.cpu) + ": " + why(e));
    }
  }
  if (o.priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.priority;
    if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); e != 0) {
      warnings.push_back("SCHED_FIFO priority " + std::to_string(o.priority) + ": " + why(e) +
                         ": the loop runs at normal priority and its timing is not real-time "
                         "(run as root, give CAP_SYS_NICE, or set `rtprio` in "
                         "/etc/security/limits.conf)");
    }
  }
  return warnings;
}

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000U +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

PeriodicTimer::PeriodicTimer(std::uint64_t period_us)
    : period_us_(period_us == 0 ? 1 : period_us), next_us_(monotonic_us() + period_us_) {}

std::uint64_t PeriodicTimer::wait() {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(next_us_ / 1'000'000U);
  ts.tv_nsec = static_cast<long>((next_us_ % 1'000'000U) * 1'000U);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const std::uint64_t now_ns = monotonic_ns();
  const std::uint64_t deadline_ns = next_us_ * 1'000U;
  last_wake_ns_ = now_ns;
  last_latency_ns_ = now_ns > deadline_ns ? now_ns - deadline_ns : 0;
  const std::uint64_t now = now_ns / 1'000U;
  const std::uint64_t late = now > next_us_ ? now - next_us_ : 0;
  if (late > max_late_us_) max_late_us_ = late;
  if (late >= period_us_) {
    ++overruns_;
    next_us_ = now + period_us_;  // skip the missed deadlines
  } else {
    next_us_ += period_us_;
  }
  return now;
}

}  // namespace lqdg::host
