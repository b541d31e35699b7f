// TruthCsvWriter: the plant loop's side never waits for the writer. A sink that blocks stands in
// for a disk under writeback; the producer keeps going, drops are counted exactly, nothing is lost
// that was accepted, and close() flushes everything.
#include "exc/sim/truth_csv.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <condition_variable>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace exc::sim {
namespace {

Truth row(int i) {
  Truth t;
  t.time_ns = static_cast<std::int64_t>(i) * 10'000'000;
  t.theta_rad = {0.1 * i, 1.7, -0.3};
  t.plc_state = static_cast<std::uint8_t>(i % 4);
  return t;
}

/// A sink that blocks on its second line (the first row) until released.
struct BlockingSink {
  std::mutex m;
  std::condition_variable cv;
  bool entered = false;
  bool released = false;
  std::vector<std::string> lines;

  void operator()(const char* line, std::size_t n) {
    std::unique_lock<std::mutex> lock(m);
    lines.emplace_back(line, n);
    if (lines.size() == 2) {
      entered = true;
      cv.notify_all();
      cv.wait(lock, [&] { return released; });
    }
  }
  void wait_entered() {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return entered; });
  }
  void release() {
    std::lock_guard<std::mutex> lock(m);
    released = true;
    cv.notify_all();
  }
};

TEST(TruthCsvWriter, AStalledWriterNeverStallsTheProducerAndDropsAreCounted) {
  BlockingSink sink;
  TruthCsvWriter w([&sink](const char* l, std::size_t n) { sink(l, n); }, 64);
  ASSERT_EQ(w.capacity(), 64u);
  ASSERT_TRUE(w.push(row(0)));
  sink.wait_entered();  // the writer holds row 0 and is stuck in the "disk"
  // The ring has all 64 slots free again (row 0 was taken out before the write): 64 more fit,
  // the next 100 are dropped. If push() waited for the writer, this loop would never finish.
  int accepted = 0;
  for (int i = 1; i <= 164; ++i) accepted += w.push(row(i)) ? 1 : 0;
  EXPECT_EQ(accepted, 64);
  EXPECT_EQ(w.dropped(), 100u);
  EXPECT_EQ(w.pushed(), 165u);
  sink.release();
  ASSERT_TRUE(w.close());
  EXPECT_EQ(w.written(), 65u);
  ASSERT_EQ(sink.lines.size(), 66u);  // header + row 0 + 64 accepted
  EXPECT_EQ(sink.lines[0], truth_csv_header());
  // The accepted rows in order: 0, then 1..64.
  char want[1024];
  for (int i : {0, 1, 64}) {
    ASSERT_GT(format_truth_csv_row(want, sizeof want, row(i)), 0u);
    EXPECT_EQ(sink.lines[static_cast<std::size_t>(i) + 1], want) << i;
  }
  EXPECT_FALSE(w.push(row(999)));  // after close: dropped, not written
  EXPECT_EQ(w.dropped(), 101u);
}

TEST(TruthCsvWriter, WritesEveryRowToTheFileAndFlushesAtClose) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("exc_truth_csv_test_" + std::to_string(::getpid()) + ".csv"))
          .string();
  {
    TruthCsvWriter w(path, 8);
    // A full ring only ever drops (counted): retry each row until it is taken, as a test of
    // order and completeness (the plant loop never retries).
    std::uint64_t refused = 0;
    for (int i = 0; i < 500; ++i) {
      while (!w.push(row(i))) {
        ++refused;
        std::this_thread::yield();
      }
    }
    ASSERT_TRUE(w.close());
    EXPECT_EQ(w.written(), 500u);
    EXPECT_EQ(w.dropped(), refused);
    EXPECT_EQ(w.pushed(), 500u + refused);
  }
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  std::filesystem::remove(path);
  ASSERT_EQ(lines.size(), 501u);
  EXPECT_EQ(lines[0] + "\n", truth_csv_header());
  EXPECT_EQ(lines[1].rfind("0.0000,0.000000,1.700000,-0.300000,", 0), 0u) << lines[1];
  EXPECT_EQ(lines[500].rfind("4.9900,49.900000,", 0), 0u) << lines[500];
  // Every row has the header's 101 columns (28 of the arm, 9 + 64 of the soil).
  const std::string header = truth_csv_header();
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 100);
  for (const std::string& l : {lines[1], lines[250], lines[500]})
    EXPECT_EQ(std::count(l.begin(), l.end(), ','), 100) << l;
}

TEST(TruthCsvWriter, AFileThatCannotBeOpenedIsNamed) {
  try {
    TruthCsvWriter w("/nonexistent-dir/truth.csv");
    ADD_FAILURE() << "opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/truth.csv"), std::string::npos) << e.what();
  }
}

TEST(TruthCsvWriter, SynchronousRowMatchesTheFormatter) {
  char buf[4096];
  const std::size_t n = format_truth_csv_row(buf, sizeof buf, row(3));
  ASSERT_GT(n, 0u);
  EXPECT_EQ(buf[n - 1], '\n');
  EXPECT_EQ(format_truth_csv_row(buf, 20, row(3)), 0u);  // does not fit: nothing half-written claimed
}

}  // namespace
}  // namespace exc::sim
