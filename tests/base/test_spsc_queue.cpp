// The bounded lock-free SPSC queue (include/lqdg/base/spsc_queue.hpp): order, full-queue drops and
// their count, the high-water mark, in-place push, and a two-thread stress test in which the
// consumer sees strictly increasing sequence numbers with gaps exactly where drops were
// counted (received + dropped == pushed attempts).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

#include "lqdg/base/spsc_queue.hpp"

namespace {

struct Rec {
  std::uint64_t seq = 0;
  std::array<double, 5> payload{};  // a record larger than a word, checked for tearing
};

Rec make(std::uint64_t s) {
  Rec r;
  r.seq = s;
  for (std::size_t k = 0; k < r.payload.size(); ++k) {
    r.payload[k] = static_cast<double>(s) * 3.0 + static_cast<double>(k);
  }
  return r;
}

bool intact(const Rec& r) {
  for (std::size_t k = 0; k < r.payload.size(); ++k) {
    if (r.payload[k] != static_cast<double>(r.seq) * 3.0 + static_cast<double>(k)) return false;
  }
  return true;
}

TEST(SpscQueue, PreservesOrderAcrossWrapAround) {
  lqdg::SpscQueue<Rec, 8> q;
  std::uint64_t next_in = 0, next_out = 0;
  // Pushes and pops in uneven batches, so head and tail wrap many times at different phases.
  auto pop_one = [&] {
    Rec r;
    ASSERT_TRUE(q.try_pop(r));
    EXPECT_EQ(r.seq, next_out++);
    EXPECT_TRUE(intact(r));
  };
  for (int round = 0; round < 50; ++round) {
    const std::size_t n_in = 1 + static_cast<std::size_t>(round % 8);
    while (q.size() > q.capacity() - n_in) pop_one();
    for (std::size_t k = 0; k < n_in; ++k) ASSERT_TRUE(q.try_push(make(next_in++)));
    for (int k = 0; k < round % 3; ++k) pop_one();
  }
  Rec r;
  while (q.try_pop(r)) EXPECT_EQ(r.seq, next_out++);
  EXPECT_EQ(next_out, next_in);
  EXPECT_EQ(q.pushed(), next_in);
  EXPECT_EQ(q.dropped(), 0U);
  EXPECT_FALSE(q.try_pop(r));
}

TEST(SpscQueue, FullQueueDropsTheNewestAndCountsIt) {
  lqdg::SpscQueue<Rec, 4> q;
  EXPECT_EQ(q.capacity(), 4U);
  for (std::uint64_t s = 0; s < 4; ++s) EXPECT_TRUE(q.try_push(make(s)));
  EXPECT_EQ(q.size(), 4U);  // every slot usable
  EXPECT_FALSE(q.try_push(make(100)));
  EXPECT_FALSE(q.try_push(make(101)));
  EXPECT_EQ(q.dropped(), 2U);
  EXPECT_EQ(q.pushed(), 4U);
  EXPECT_EQ(q.size(), 4U);
  Rec r;
  ASSERT_TRUE(q.try_pop(r));
  EXPECT_EQ(r.seq, 0U);
  EXPECT_TRUE(q.try_push(make(4)));  // room again after one pop
  for (std::uint64_t s = 1; s <= 4; ++s) {
    ASSERT_TRUE(q.try_pop(r));
    EXPECT_EQ(r.seq, s);  // the dropped ones never appear
  }
  EXPECT_FALSE(q.try_pop(r));
  EXPECT_EQ(q.dropped(), 2U);
}

TEST(SpscQueue, HighWaterMarkIsTheLargestOccupancy) {
  lqdg::SpscQueue<Rec, 16> q;
  EXPECT_EQ(q.high_water(), 0U);
  for (std::uint64_t s = 0; s < 5; ++s) (void)q.try_push(make(s));
  Rec r;
  for (int k = 0; k < 5; ++k) (void)q.try_pop(r);
  for (std::uint64_t s = 0; s < 3; ++s) (void)q.try_push(make(s));
  EXPECT_EQ(q.high_water(), 5U);
  for (std::uint64_t s = 0; s < 20; ++s) (void)q.try_push(make(s));
  EXPECT_EQ(q.high_water(), 16U);
  EXPECT_EQ(q.dropped(), 7U);  // 3 + 20 offered into 16 slots
}

TEST(SpscQueue, PushWithFillsTheSlotInPlaceAndSkipsFillWhenFull) {
  lqdg::SpscQueue<Rec, 2> q;
  int calls = 0;
  auto fill = [&calls](std::uint64_t s) {
    return [&calls, s](Rec& slot) noexcept {
      ++calls;
      slot = make(s);
    };
  };
  EXPECT_TRUE(q.try_push_with(fill(7)));
  EXPECT_TRUE(q.try_push_with(fill(8)));
  EXPECT_FALSE(q.try_push_with(fill(9)));
  EXPECT_EQ(calls, 2);
  const Rec* f = q.front();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->seq, 7U);
  EXPECT_TRUE(intact(*f));
  q.pop();
  ASSERT_NE(q.front(), nullptr);
  EXPECT_EQ(q.front()->seq, 8U);
  q.pop();
  EXPECT_EQ(q.front(), nullptr);
}

// A producer pushes 0..N-1 as fast as it can (try_push never waits; between pushes it yields
// now and then and, every 8192, waits for a sign of life from the consumer, so the threads
// overlap even on a loaded machine); a consumer pops concurrently, pausing now and then so
// the queue fills. Every record received is intact, sequence
// numbers strictly increase, every gap is made of drops, and received + dropped == N.
TEST(SpscQueue, TwoThreadStressGapsOnlyWhereDropsWereCounted) {
  constexpr std::uint64_t kN = 200'000;
  auto queue = std::make_unique<lqdg::SpscQueue<Rec, 64>>();
  auto& q = *queue;
  std::atomic<bool> done{false};
  std::vector<std::uint64_t> drop_seqs;  // written by the producer only, read after join
  drop_seqs.reserve(kN);

  std::atomic<std::uint64_t> consumed{0};  // the consumer's progress, for the checkpoints
  std::thread producer([&] {
    std::uint64_t seen = 0;
    for (std::uint64_t s = 0; s < kN; ++s) {
      if (!q.try_push(make(s))) drop_seqs.push_back(s);
      if (s % 256 == 255) std::this_thread::yield();  // gives the consumer a turn now and then
      // Checkpoint: wait (never inside try_push) until the consumer has taken something since
      // the last one, so that on a loaded machine the threads overlap for certain.
      if (s % 8192 == 8191) {
        const auto t0 = std::chrono::steady_clock::now();
        while (consumed.load(std::memory_order_acquire) == seen &&
               std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
          std::this_thread::yield();
        }
        seen = consumed.load(std::memory_order_acquire);
      }
    }
    done.store(true, std::memory_order_release);
  });

  std::uint64_t received = 0, gaps = 0, bad = 0, out_of_order = 0, received_while_producing = 0;
  std::int64_t last = -1;
  std::vector<std::uint64_t> missing;
  missing.reserve(kN);
  for (;;) {
    Rec r;
    if (q.try_pop(r)) {
      ++received;
      if (!intact(r)) ++bad;
      const auto s = static_cast<std::int64_t>(r.seq);
      if (s <= last) {
        ++out_of_order;
      } else {
        for (std::int64_t m = last + 1; m < s; ++m) missing.push_back(static_cast<std::uint64_t>(m));
        if (s != last + 1) ++gaps;
        last = s;
      }
      if (!done.load(std::memory_order_relaxed)) ++received_while_producing;
      consumed.store(received, std::memory_order_release);
      if (received % 16384 == 0) {  // let the queue fill up now and then: drops
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    } else if (done.load(std::memory_order_acquire) && q.empty()) {
      break;
    }
  }
  producer.join();
  for (auto m = static_cast<std::uint64_t>(last + 1); m < kN; ++m) missing.push_back(m);

  EXPECT_EQ(bad, 0U);
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(received + q.dropped(), kN);
  EXPECT_EQ(q.pushed(), received);
  EXPECT_EQ(q.dropped(), drop_seqs.size());
  EXPECT_EQ(missing, drop_seqs);  // the gaps are exactly the refused pushes
  EXPECT_LE(q.high_water(), q.capacity());
  EXPECT_GT(received_while_producing, 0U) << "the two threads never overlapped";
  RecordProperty("received", static_cast<int>(received));
  RecordProperty("dropped", static_cast<int>(q.dropped()));
  RecordProperty("gaps", static_cast<int>(gaps));
  RecordProperty("received_while_producing", static_cast<int>(received_while_producing));
}

}  // namespace
