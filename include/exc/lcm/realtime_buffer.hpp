// Wait-free single-producer / single-consumer handoffs between the 100 Hz loop and the LCM
// threads. Neither side ever blocks, locks or allocates; T must be trivially copyable (a plain
// fixed-size struct) so a copy is a memcpy.
//
//  - LatestValue<T>: a triple buffer. The writer always succeeds and overwrites; the reader gets
//    the newest value written since its last successful read (older ones are skipped). Use for
//    state snapshots and teleop samples, where only the newest value matters.
//  - SpscQueue<T, N>: a bounded ring. try_push fails when full (nothing is overwritten); use for
//    task commands, where every accepted command must reach the loop in order.
//
// Exactly one thread may write and exactly one (other) thread may read each object.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace exc::lcm {

inline constexpr std::size_t kCacheLine = 64;

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue<T> needs a trivially copyable T");

 public:
  /// Writer side. Wait-free. Returns false if the previous value was never read (it is now lost).
  bool write(const T& value) noexcept {
    slots_[back_].value = value;
    const std::uint8_t prev =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(prev & kIndex);
    return (prev & kFresh) == 0;
  }

  /// Reader side. Wait-free. Copies the newest unread value into out and returns true, or leaves
  /// out untouched and returns false if nothing new was written since the last read.
  bool try_read(T& out) noexcept {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    const std::uint8_t prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(prev & kIndex);
    out = slots_[front_].value;
    return true;
  }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  struct alignas(kCacheLine) Slot {
    T value{};
  };
  std::array<Slot, 3> slots_{};
  alignas(kCacheLine) std::atomic<std::uint8_t> middle_{1};  // index of the shared slot | kFresh
  alignas(kCacheLine) std::uint8_t back_ = 0;                // writer-owned slot
  alignas(kCacheLine) std::uint8_t front_ = 2;               // reader-owned slot
};

template <class T, std::size_t N>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue<T> needs a trivially copyable T");
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscQueue capacity must be a power of two");

 public:
  /// Producer side. Wait-free. Returns false (and drops value) if the queue is full.
  bool try_push(const T& value) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) == N) return false;
    slots_[tail & (N - 1)] = value;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. Wait-free. Pops the oldest value into out; false if empty.
  bool try_pop(T& out) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return false;
    out = slots_[head & (N - 1)];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  static constexpr std::size_t capacity() noexcept { return N; }

 private:
  std::array<T, N> slots_{};
  alignas(kCacheLine) std::atomic<std::size_t> head_{0};
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};
};

}  // namespace exc::lcm
