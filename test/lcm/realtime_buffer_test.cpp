// LatestValue (triple buffer) and SpscQueue: semantics, and consistency under two threads.
#include "exc/lcm/realtime_buffer.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace exc::lcm {
namespace {

TEST(LatestValue, EmptyUntilWritten) {
  LatestValue<int> v;
  int out = -1;
  EXPECT_FALSE(v.try_read(out));
  EXPECT_EQ(out, -1);
}

TEST(LatestValue, ReaderGetsNewestOnce) {
  LatestValue<int> v;
  EXPECT_TRUE(v.write(1));
  EXPECT_FALSE(v.write(2));  // 1 was never read
  EXPECT_FALSE(v.write(3));
  int out = 0;
  ASSERT_TRUE(v.try_read(out));
  EXPECT_EQ(out, 3);
  EXPECT_FALSE(v.try_read(out));
  EXPECT_TRUE(v.write(4));
  ASSERT_TRUE(v.try_read(out));
  EXPECT_EQ(out, 4);
}

struct Block {
  std::uint64_t n = 0;
  std::array<std::uint64_t, 31> copy{};  // every element == n if the copy was not torn
};

TEST(LatestValue, NoTornReadsAndMonotonicUnderConcurrency) {
  LatestValue<Block> v;
  constexpr std::uint64_t kWrites = 200000;
  std::thread writer([&] {
    Block b;
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      b.n = i;
      b.copy.fill(i);
      v.write(b);
    }
  });
  std::uint64_t last = 0, reads = 0;
  Block b;
  while (last < kWrites) {
    if (!v.try_read(b)) continue;
    ++reads;
    for (const auto c : b.copy) ASSERT_EQ(c, b.n);
    ASSERT_GT(b.n, last);
    last = b.n;
  }
  writer.join();
  EXPECT_EQ(last, kWrites);
  EXPECT_GT(reads, 0u);
}

TEST(SpscQueue, FifoAndBounded) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));
  int out = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(q.try_pop(out));
}

TEST(SpscQueue, EveryItemOnceInOrderUnderConcurrency) {
  SpscQueue<std::uint64_t, 8> q;
  constexpr std::uint64_t kItems = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kItems;) {
      if (q.try_push(i)) ++i;
    }
  });
  std::uint64_t expected = 1, out = 0;
  while (expected <= kItems) {
    if (q.try_pop(out)) {
      ASSERT_EQ(out, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_FALSE(q.try_pop(out));
}

}  // namespace
}  // namespace exc::lcm
