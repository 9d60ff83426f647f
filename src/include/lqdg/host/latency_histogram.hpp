// The control loop's timing as distributions, recorded by the real-time thread without
// allocating or blocking, read by other threads (the stats publisher, the console) at any time.
//
// LatencyHistogram: durations in nanoseconds, in a fixed table of log-linear bins (as HDR
// histograms do): every value below 512 ns has its own bin; above, each power of two is split
// into 256 bins, so a bin is at most 1/256 (0.4 %) of its value wide — 1 ns at 0.5 µs, 32 ns at
// 10 µs, 4 µs at 1 ms — up to 2^40 ns (18 minutes; longer ones go into the last bin, the exact
// maximum is kept beside). 8,448 bins of 32-bit counts: 33 KB, allocated with the object.
// A percentile is the upper edge of the bin where the cumulative count first reaches it, so it
// never understates (capped at the exact maximum).
//
// Threads: one writer (record(), the loop thread) and any number of readers (summary()). The
// counters are relaxed atomics written by load + store, which on x86-64 and aarch64 are plain
// moves; a reader may see a record half-applied (the count ahead of a bin), never a torn value,
// so a summary taken while the loop runs is off by at most the records of that instant.
//
// LoopTiming: the two histograms the loop keeps — wake-up latency (deadline to wake-up, what
// cyclictest measures) and step run time (the firmware's work in one period) — and the overrun
// count, published on LQDG_STATS (lcm/stats_t.lcm) and in lqdg-fw's JSON summary.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace lqdg::host {

/// What a summary reports, in microseconds.
struct LatencySummary {
  std::uint64_t count = 0;
  double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0, mean_us = 0.0;
};

class LatencyHistogram {
 public:
  static constexpr unsigned kSubBits = 8;                    ///< 256 bins per power of two
  static constexpr std::uint64_t kExact = 2U << kSubBits;    ///< 512: values below, one bin each
  static constexpr unsigned kMaxBits = 40;                   ///< values up to 2^40 ns
  static constexpr std::size_t kBins =
      kExact + (kMaxBits - kSubBits - 1) * (std::size_t{1} << kSubBits);

  /// The bin of `ns`.
  [[nodiscard]] static constexpr std::size_t bin_of(std::uint64_t ns) {
    if (ns < kExact) return static_cast<std::size_t>(ns);
    const unsigned width = static_cast<unsigned>(std::bit_width(ns));  // >= kSubBits + 2
    if (width > kMaxBits) return kBins - 1;
    const unsigned shift = width - kSubBits - 1;                        // >= 1
    return static_cast<std::size_t>(kExact + (shift - 1) * (std::uint64_t{1} << kSubBits) +
                                    ((ns >> shift) - (std::uint64_t{1} << kSubBits)));
  }
  /// The largest value that falls into bin `b`.
  [[nodiscard]] static constexpr std::uint64_t upper_edge(std::size_t b) {
    if (b < kExact) return b;
    const std::uint64_t k = b - kExact;
    const unsigned shift = static_cast<unsigned>(k >> kSubBits) + 1;
    const std::uint64_t sub = (k & ((std::uint64_t{1} << kSubBits) - 1)) + (std::uint64_t{1} << kSubBits);
    return ((sub + 1) << shift) - 1;
  }

  /// Real-time safe (one writer thread only).
  void record(std::uint64_t ns) {
    std::atomic<std::uint32_t>& b = bins_[bin_of(ns)];
    const std::uint32_t v = b.load(std::memory_order_relaxed);
    if (v != UINT32_MAX) b.store(v + 1, std::memory_order_relaxed);  // saturates (years at 500 Hz)
    count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    sum_.store(sum_.load(std::memory_order_relaxed) + ns, std::memory_order_relaxed);
    if (ns > max_.load(std::memory_order_relaxed)) max_.store(ns, std::memory_order_relaxed);
  }

  [[nodiscard]] std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t max_ns() const { return max_.load(std::memory_order_relaxed); }

  /// The smallest bin edge v such that a fraction >= q of the records is <= v (ns), for each
  /// q of `qs` (each in (0, 1]); 0 when empty. One pass over the bins.
  template <std::size_t N>
  [[nodiscard]] std::array<std::uint64_t, N> percentiles_ns(const std::array<double, N>& qs) const {
    std::array<std::uint64_t, N> out{};
    std::uint64_t total = 0;
    for (const auto& b : bins_) total += b.load(std::memory_order_relaxed);
    if (total == 0) return out;
    std::array<std::uint64_t, N> want{};
    for (std::size_t j = 0; j < N; ++j) {
      // ceil(q * total), in [1, total]
      const double x = qs[j] * static_cast<double>(total);
      auto w = static_cast<std::uint64_t>(x);
      if (static_cast<double>(w) < x) ++w;
      want[j] = w == 0 ? 1 : (w > total ? total : w);
      out[j] = max_ns();
    }
    const std::uint64_t mx = max_ns();
    std::uint64_t seen = 0;
    std::size_t done = 0;
    for (std::size_t i = 0; i < kBins && done < N; ++i) {
      const std::uint32_t c = bins_[i].load(std::memory_order_relaxed);
      if (c == 0) continue;
      seen += c;
      for (std::size_t j = 0; j < N; ++j) {
        if (want[j] != 0 && seen >= want[j]) {
          const std::uint64_t edge = upper_edge(i);
          out[j] = edge < mx && i + 1 < kBins ? edge : mx;  // the last bin is open-ended
          want[j] = 0;
          ++done;
        }
      }
    }
    return out;
  }
  [[nodiscard]] std::uint64_t percentile_ns(double q) const {
    return percentiles_ns(std::array<double, 1>{q})[0];
  }

  [[nodiscard]] LatencySummary summary() const {
    LatencySummary s;
    const auto p = percentiles_ns(std::array<double, 3>{0.50, 0.99, 0.999});
    s.count = count();
    s.p50_us = static_cast<double>(p[0]) * 1e-3;
    s.p99_us = static_cast<double>(p[1]) * 1e-3;
    s.p999_us = static_cast<double>(p[2]) * 1e-3;
    s.max_us = static_cast<double>(max_ns()) * 1e-3;
    s.mean_us = s.count == 0 ? 0.0
                             : static_cast<double>(sum_.load(std::memory_order_relaxed)) * 1e-3 /
                                   static_cast<double>(s.count);
    return s;
  }

  /// The count in bin `b` (tests, and a full dump).
  [[nodiscard]] std::uint32_t bin_count(std::size_t b) const {
    return bins_[b].load(std::memory_order_relaxed);
  }

 private:
  std::array<std::atomic<std::uint32_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0}, sum_{0}, max_{0};
};

/// The loop's timing: written by the loop thread, read by anyone.
struct LoopTiming {
  LatencyHistogram wake;   ///< deadline to wake-up (ns)
  LatencyHistogram step;   ///< the firmware's work in one period (ns)
  std::atomic<std::uint64_t> overruns{0};  ///< wake-ups a whole period or more late
};

}  // namespace lqdg::host
