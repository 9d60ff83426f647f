// A bounded, lock-free, single-producer single-consumer queue of fixed-size records.
//
// The control loop hands each step's telemetry record to a non-real-time thread through it:
// try_push() never blocks, never allocates and never waits for the consumer; when the queue
// is full it refuses the record and counts a drop (the newest record is lost, the ones already
// queued keep their order). The storage is a member array sized at compile time, so the queue
// lives wherever its owner puts it (a static, a member, never the heap by itself).
//
// Exactly one thread may call the producer functions (try_push, try_push_with) and exactly one
// thread the consumer functions (try_pop, front/pop). The counters may be read from any thread.
//
// head_ and tail_ are free-running counters (slot = counter & (Capacity − 1)), so all Capacity
// slots are usable and full/empty need no spare slot: size = head − tail. The producer
// publishes a record with a release store of head_ after writing the slot; the consumer reads
// head_ with acquire before reading the slot, and releases the slot with a release store of
// tail_, which the producer reads with acquire before overwriting it. Wrap-around of the
// counters is harmless (unsigned arithmetic, Capacity a power of two).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace lqdg {

template <typename T, std::size_t Capacity>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue holds trivially copyable records");
  static_assert(std::is_default_constructible_v<T>, "SpscQueue's slots are default-constructed");
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0,
                "SpscQueue capacity must be a power of two, at least 2");

 public:
  using value_type = T;
  static constexpr std::size_t kCapacity = Capacity;

  SpscQueue() = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

  // ---- producer -------------------------------------------------------------------------

  /// Copies `value` in; false (and one more drop counted) if the queue is full. Never blocks.
  bool try_push(const T& value) noexcept {
    return try_push_with([&value](T& slot) noexcept { slot = value; });
  }

  /// Lets `fill(T&)` write the record straight into the free slot (no intermediate copy of a
  /// large record); `fill` must be noexcept. False, and a drop counted, if the queue is full:
  /// `fill` is then not called.
  template <typename Fill>
  bool try_push_with(Fill&& fill) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);  // only we write it
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t used = head - tail;
    if (used >= Capacity) {
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      return false;
    }
    fill(slots_[head & kMask]);
    head_.store(head + 1, std::memory_order_release);
    pushed_.store(pushed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    // `used + 1` is the occupancy right after this push as far as the producer can know (the
    // consumer may already have taken some): the mark is never below the true maximum.
    if (used + 1 > high_water_.load(std::memory_order_relaxed)) {
      high_water_.store(used + 1, std::memory_order_relaxed);
    }
    return true;
  }

  // ---- consumer -------------------------------------------------------------------------

  /// Moves the oldest record to `out`; false if the queue is empty. Never blocks.
  bool try_pop(T& out) noexcept {
    const T* f = front();
    if (f == nullptr) return false;
    out = *f;
    pop();
    return true;
  }

  /// The oldest record, read in place (valid until pop()), or nullptr if the queue is empty.
  [[nodiscard]] const T* front() const noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // only we write it
    const std::size_t head = head_.load(std::memory_order_acquire);
    return head == tail ? nullptr : &slots_[tail & kMask];
  }

  /// Releases the record front() returned; call only after a non-null front().
  void pop() noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    tail_.store(tail + 1, std::memory_order_release);
  }

  // ---- any thread -----------------------------------------------------------------------

  /// Records waiting now (a snapshot: either side may move right after).
  [[nodiscard]] std::size_t size() const noexcept {
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t n = head - tail;
    return n > Capacity ? Capacity : n;  // a torn pair of snapshots can only overstate
  }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }

  /// Records accepted by try_push since construction.
  [[nodiscard]] std::size_t pushed() const noexcept {
    return pushed_.load(std::memory_order_relaxed);
  }
  /// Records refused because the queue was full.
  [[nodiscard]] std::size_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }
  /// The most records that were ever waiting at once (as the producer saw it after a push).
  [[nodiscard]] std::size_t high_water() const noexcept {
    return high_water_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::size_t kMask = Capacity - 1;
  // Keeps the producer's and the consumer's indices on separate cache lines (64 bytes on every
  // target this runs on; std::hardware_destructive_interference_size warns in headers on GCC).
  static constexpr std::size_t kCacheLine = 64;

  // Every counter is a std::size_t: lock-free on every target (a 64-bit atomic is not on a
  // Cortex-M4F); the drop and push counts wrap at 2^32 there (99 days of 500 Hz records).
  alignas(kCacheLine) std::atomic<std::size_t> head_{0};  ///< written by the producer
  std::atomic<std::size_t> pushed_{0};                    ///< written by the producer
  std::atomic<std::size_t> dropped_{0};                   ///< written by the producer
  std::atomic<std::size_t> high_water_{0};                ///< written by the producer
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};  ///< written by the consumer
  alignas(kCacheLine) std::array<T, Capacity> slots_{};

  static_assert(std::atomic<std::size_t>::is_always_lock_free);
};

}  // namespace lqdg
