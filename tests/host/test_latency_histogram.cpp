// The loop's fixed-size latency histogram (src/include/lqdg/host/latency_histogram.hpp): its
// bins tile the range with no gap or overlap and the promised width, and its percentiles
// bracket the exact ones (computed here independently, by sorting the samples): never below,
// at most one bin (1/256 of the value) above, and the maximum exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "lqdg/host/latency_histogram.hpp"

namespace {

using lqdg::host::LatencyHistogram;

/// The exact percentile of the definition the histogram uses: the smallest sample v with at
/// least ceil(q n) samples <= v.
std::uint64_t exact_percentile(std::vector<std::uint64_t> v, double q) {
  std::sort(v.begin(), v.end());
  auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  k = std::clamp<std::size_t>(k, 1, v.size());
  return v[k - 1];
}

TEST(LatencyHistogram, BinsTileTheRangeWithTheirWidth) {
  std::uint64_t expected_lower = 0;
  for (std::size_t b = 0; b < LatencyHistogram::kBins; ++b) {
    const std::uint64_t hi = LatencyHistogram::upper_edge(b);
    ASSERT_GE(hi, expected_lower) << "bin " << b;
    ASSERT_EQ(LatencyHistogram::bin_of(expected_lower), b) << "lower edge of bin " << b;
    ASSERT_EQ(LatencyHistogram::bin_of(hi), b) << "upper edge of bin " << b;
    // width: 1 below 512 ns, else at most 1/256 of the lower edge
    const std::uint64_t width = hi - expected_lower + 1;
    if (b < LatencyHistogram::kExact) {
      ASSERT_EQ(width, 1U);
    } else {
      ASSERT_LE(width * 256, expected_lower) << "bin " << b;
    }
    expected_lower = hi + 1;
  }
  EXPECT_EQ(expected_lower, std::uint64_t{1} << LatencyHistogram::kMaxBits);
  // beyond the range: the last bin
  EXPECT_EQ(LatencyHistogram::bin_of(std::uint64_t{1} << 50), LatencyHistogram::kBins - 1);
  EXPECT_EQ(LatencyHistogram::bin_of(UINT64_MAX), LatencyHistogram::kBins - 1);
}

TEST(LatencyHistogram, EmptyReportsZeros) {
  auto h = std::make_unique<LatencyHistogram>();
  const auto s = h->summary();
  EXPECT_EQ(s.count, 0U);
  EXPECT_EQ(s.p50_us, 0.0);
  EXPECT_EQ(s.p999_us, 0.0);
  EXPECT_EQ(s.max_us, 0.0);
  EXPECT_EQ(h->percentile_ns(1.0), 0U);
}

TEST(LatencyHistogram, PercentilesBracketTheExactOnes) {
  // Latency-like samples: a log-normal body around 30 µs with a heavy tail up to seconds.
  std::mt19937_64 rng(11);
  std::lognormal_distribution<double> body(std::log(30'000.0), 0.4);
  std::uniform_real_distribution<double> tail(0.0, 1.0);
  for (const std::size_t n : {1U, 7U, 1000U, 123'457U}) {
    auto h = std::make_unique<LatencyHistogram>();
    std::vector<std::uint64_t> v;
    for (std::size_t i = 0; i < n; ++i) {
      double x = body(rng);
      if (tail(rng) < 0.002) x *= 1.0 + 1e4 * tail(rng);
      const auto ns = static_cast<std::uint64_t>(x);
      v.push_back(ns);
      h->record(ns);
    }
    EXPECT_EQ(h->count(), n);
    EXPECT_EQ(h->max_ns(), *std::max_element(v.begin(), v.end()));
    for (const double q : {0.001, 0.5, 0.9, 0.99, 0.999, 0.9999, 1.0}) {
      const std::uint64_t exact = exact_percentile(v, q);
      const std::uint64_t got = h->percentile_ns(q);
      EXPECT_GE(got, exact) << "n " << n << " q " << q;
      EXPECT_LE(got, exact + exact / 256 + 1) << "n " << n << " q " << q;
    }
    const auto p = h->percentiles_ns(std::array<double, 3>{0.5, 0.99, 0.999});
    EXPECT_EQ(p[0], h->percentile_ns(0.5));
    EXPECT_EQ(p[1], h->percentile_ns(0.99));
    EXPECT_EQ(p[2], h->percentile_ns(0.999));
  }
}

TEST(LatencyHistogram, SmallValuesAreExact) {
  auto h = std::make_unique<LatencyHistogram>();
  for (std::uint64_t ns = 0; ns < 500; ++ns) h->record(ns);
  EXPECT_EQ(h->percentile_ns(0.5), 249U);  // the 250th of 0..499
  EXPECT_EQ(h->percentile_ns(1.0), 499U);
  const auto s = h->summary();
  EXPECT_DOUBLE_EQ(s.mean_us, 249.5e-3);
}

TEST(LatencyHistogram, HugeValuesLandInTheLastBinWithTheExactMaximum) {
  auto h = std::make_unique<LatencyHistogram>();
  h->record(5);
  h->record(std::uint64_t{1} << 45);  // 9.8 hours
  EXPECT_EQ(h->bin_count(LatencyHistogram::kBins - 1), 1U);
  EXPECT_EQ(h->percentile_ns(1.0), std::uint64_t{1} << 45);
  EXPECT_EQ(h->percentile_ns(0.5), 5U);
}

// One writer, one reader at the same time (as the loop and the stats thread): the reader's
// counts never run backwards and end at the writer's.
TEST(LatencyHistogram, ReadWhileWritten) {
  auto h = std::make_unique<LatencyHistogram>();
  std::atomic<bool> done{false};
  std::uint64_t last = 0;
  bool monotonic = true;
  std::thread reader([&] {
    while (!done.load()) {
      const auto s = h->summary();
      monotonic = monotonic && s.count >= last;
      last = s.count;
    }
  });
  for (std::uint64_t i = 0; i < 200'000; ++i) h->record(1'000 + (i % 50'000));
  done.store(true);
  reader.join();
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(h->summary().count, 200'000U);
  EXPECT_EQ(h->max_ns(), 50'999U);
}

}  // namespace
