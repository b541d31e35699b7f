// The session log (session_log.hpp) on its own: what goes in comes out in the formats promised
// (candump lines the replay parser reads, an LCM event log, event lines), a full ring drops and
// counts instead of waiting, each file is rotated at its bound and the oldest session files go
// when the total is exceeded.
#include "session_log.hpp"

#include <lcm/eventlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "../support/malloc_counter.hpp"
#include "exc/can/candump.hpp"
#include "exc/lcm/channels.hpp"

namespace exc::daemon {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("exc_session_log_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

can::CanFrame frame(std::uint32_t id, std::uint8_t b) {
  can::CanFrame f;
  f.id = id;
  f.extended = true;
  f.len = 8;
  f.data.fill(b);
  return f;
}

lcm::ArmStateSnapshot state(std::int64_t seq, std::int8_t mode, std::int32_t fault) {
  lcm::ArmStateSnapshot s;
  s.seq = seq;
  s.time_ns = seq * 10'000'000;
  s.mode = mode;
  s.fault_code = fault;
  s.theta = {0.1 * static_cast<double>(seq % 7), 0.2, 0.3};
  if (fault != 0) s.set_fault_text("stick stale");
  return s;
}

std::vector<fs::path> files_of(const fs::path& dir, const std::string& kind) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find("-" + kind + "-") != std::string::npos) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string slurp(const std::vector<fs::path>& files) {
  std::string text;
  for (const fs::path& p : files) {
    std::ifstream in(p);
    text += std::string(std::istreambuf_iterator<char>(in), {});
  }
  return text;
}

TEST(SessionLog, RecordsFramesStatesAndEventsInTheirFormats) {
  const fs::path dir = fresh_dir("formats");
  lcm::InMemoryTransport transport;
  SessionLogOptions o;
  o.dir = dir.string();
  {
    SessionLog log(o, transport);
    struct Null final : StateSink {
      int states = 0;
      void publish_state(const lcm::ArmStateSnapshot&) noexcept override { ++states; }
      void publish_task_status(const lcm::TaskStatusSnapshot&) noexcept override {}
    } inner;
    StateSink& sink = log.sink(inner);
    log.start();
    for (int i = 0; i < 100; ++i) {
      log.record_frame(frame(0x18FF0001u + static_cast<std::uint32_t>(i % 4), static_cast<std::uint8_t>(i)),
                       i * 2'500'000);
      // A fault from cycle 40 to 59, the mode goes to joint teleop at 20.
      sink.publish_state(state(i, i < 20 ? 0 : 1, i >= 40 && i < 60 ? 7 : 0));
    }
    lcm::TaskStatusSnapshot ts;
    ts.state = exc::task_status_t::STATE_FAILED;
    ts.task_seq = 3;
    ts.set_message("teleop deadman released");
    sink.publish_task_status(ts);
    // A command as it was on the wire: the receiver thread's handler.
    const std::uint8_t bytes[] = {1, 2, 3, 4};
    transport.publish(lcm::kTeleopChannel, bytes);
    (void)transport.handle(0);
    log.stop();
    EXPECT_EQ(inner.states, 100);  // forwarded to the real sink, every one
    const SessionLogCounts c = log.counts();
    EXPECT_EQ(c.can_frames, 100u);
    EXPECT_EQ(c.lcm_events, 100u + 1u + 1u);
    EXPECT_EQ(c.dropped, 0u);
    EXPECT_EQ(c.write_errors, 0u);
  }
  // The CAN log: candump lines the replay bus's parser reads back, in order, with the data.
  std::ifstream can_in(files_of(dir, "can").at(0));
  std::string line;
  int n = 0;
  std::int64_t last_t = -1;
  while (std::getline(can_in, line)) {
    can::CandumpRecord r;
    ASSERT_EQ(can::parse_candump_line(line, r).kind, can::CandumpLineKind::kFrame) << line;
    EXPECT_EQ(r.frame.id, 0x18FF0001u + static_cast<std::uint32_t>(n % 4));
    EXPECT_EQ(r.frame.data[0], static_cast<std::uint8_t>(n));
    EXPECT_GT(r.frame.timestamp_ns, last_t);
    if (last_t >= 0) {
      EXPECT_NEAR(static_cast<double>(r.frame.timestamp_ns - last_t), 2.5e6, 1e3);
    }
    last_t = r.frame.timestamp_ns;
    ++n;
  }
  EXPECT_EQ(n, 100);
  // The LCM log: every EXC_STATE decodes, in order; the status and the wire's command are there.
  lcm_eventlog_t* lg = lcm_eventlog_create(files_of(dir, "lcm").at(0).c_str(), "r");
  ASSERT_NE(lg, nullptr);
  int states = 0, statuses = 0, teleop = 0;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(lg)) {
    const std::string ch(ev->channel, static_cast<std::size_t>(ev->channellen));
    if (ch == lcm::kStateChannel) {
      exc::arm_state_t m;
      ASSERT_EQ(m.decode(ev->data, 0, ev->datalen), ev->datalen);
      EXPECT_EQ(m.seq, states);
      ++states;
    }
    statuses += ch == lcm::kTaskStatusChannel;
    teleop += ch == lcm::kTeleopChannel && ev->datalen == 4;
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(lg);
  EXPECT_EQ(states, 100);
  EXPECT_EQ(statuses, 1);
  EXPECT_EQ(teleop, 1);
  // The events: the mode change, the fault with its reason and its end, the task's outcome.
  const std::string events = slurp(files_of(dir, "events"));
  EXPECT_NE(events.find("mode neutral -> joint teleop"), std::string::npos) << events;
  EXPECT_NE(events.find("fault 7: stick stale"), std::string::npos) << events;
  EXPECT_NE(events.find("no fault"), std::string::npos) << events;
  EXPECT_NE(events.find("failed: teleop deadman released"), std::string::npos) << events;
  fs::remove_all(dir);
}

TEST(SessionLog, AFullRingDropsAndCountsWithoutWaiting) {
  const fs::path dir = fresh_dir("drops");
  lcm::InMemoryTransport transport;
  SessionLogOptions o;
  o.dir = dir.string();
  SessionLog log(o, transport);  // the writer not started: nothing drains the ring
  const int pushed = static_cast<int>(SessionLog::kFrameRing) + 500;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < pushed; ++i) log.record_frame(frame(0x100, 1), i);
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(log.counts().dropped, 500u);
  EXPECT_LT(us / pushed, 5.0) << "a push must not wait";  // ~20 ns each on this class of machine
  log.start();
  log.stop();
  EXPECT_EQ(log.counts().can_frames, SessionLog::kFrameRing);
  EXPECT_NE(slurp(files_of(dir, "events")).find("500 records dropped"), std::string::npos);
  fs::remove_all(dir);
}

// A bus that always has a frame: what the LoggingBus records on the loop's side.
class ChattyBus final : public can::CanBus {
 public:
  can::IoStatus send(const can::CanFrame&) noexcept override { return can::IoStatus::kOk; }
  can::IoStatus receive(can::CanFrame& f, std::int64_t) noexcept override {
    f = frame(0x18F02901u, 7);
    f.timestamp_ns = ++t_;
    return can::IoStatus::kOk;
  }
  [[nodiscard]] can::BusStats stats() const noexcept override { return {}; }
  [[nodiscard]] can::BusState state() const noexcept override { return can::BusState::kActive; }

 private:
  std::int64_t t_ = 0;
};

TEST(SessionLog, TheLoopsSideNeitherAllocatesNorWaits) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  const fs::path dir = fresh_dir("alloc");
  lcm::InMemoryTransport transport;
  SessionLogOptions o;
  o.dir = dir.string();
  SessionLog log(o, transport);  // the writer not started: the rings fill and then drop
  struct Null final : StateSink {
    void publish_state(const lcm::ArmStateSnapshot&) noexcept override {}
    void publish_task_status(const lcm::TaskStatusSnapshot&) noexcept override {}
  } inner;
  StateSink& sink = log.sink(inner);
  std::unique_ptr<can::CanBus> bus = log.wrap(std::make_unique<ChattyBus>());
  const lcm::ArmStateSnapshot s = state(1, 1, 0);
  lcm::TaskStatusSnapshot ts;
  std::array<can::CanFrame, 8> batch{};
  const long before = g_allocations;
  g_armed = true;
  for (int i = 0; i < 10000; ++i) {  // far more than every ring holds
    (void)bus->send(frame(0x0CFF1027u, 1));
    can::CanFrame f;
    (void)bus->receive(f, 0);
    (void)bus->drain(batch);
    sink.publish_state(s);
    sink.publish_task_status(ts);
  }
  g_armed = false;
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_GT(log.counts().dropped, 0u);
  fs::remove_all(dir);
}

TEST(SessionLog, RotatesEachFileAndBoundsTheTotal) {
  const fs::path dir = fresh_dir("rotate");
  fs::create_directories(dir);
  // An older session's file: the oldest, deleted first when the total is exceeded.
  { std::ofstream(dir / "session-20000101T000000Z-can-0000.log") << std::string(30000, 'x'); }
  lcm::InMemoryTransport transport;
  SessionLogOptions o;
  o.dir = dir.string();
  o.max_file_bytes = 8000;
  o.max_total_bytes = 40000;
  SessionLog log(o, transport);
  log.start();
  for (int i = 0; i < 3000; ++i) {
    log.record_frame(frame(0x18FF0001u, static_cast<std::uint8_t>(i)), std::int64_t{i} * 1'000'000);
    if (i % 50 == 49) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the ring drains
  }
  log.stop();
  const SessionLogCounts c = log.counts();
  EXPECT_EQ(c.dropped, 0u);
  EXPECT_EQ(c.can_frames, 3000u);
  EXPECT_GT(c.files_opened, 10u);  // ~130 kB of candump lines in 8 kB files
  EXPECT_GT(c.files_deleted, 1u);
  EXPECT_FALSE(fs::exists(dir / "session-20000101T000000Z-can-0000.log"));
  std::uintmax_t total = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_LE(e.file_size(), o.max_file_bytes + can::kCandumpMaxLine) << e.path();
    total += e.file_size();
  }
  // The bound holds but for the files still open when it was last enforced.
  EXPECT_LE(total, o.max_total_bytes + 3 * o.max_file_bytes);
  // What is left is the newest part: the last frame is in it.
  const std::vector<fs::path> can_files = files_of(dir, "can");
  ASSERT_FALSE(can_files.empty());
  EXPECT_NE(slurp({can_files.back()}).find("#B7B7B7B7B7B7B7B7"), std::string::npos);  // frame 2999: 0xB7
  fs::remove_all(dir);
}

}  // namespace
}  // namespace exc::daemon
