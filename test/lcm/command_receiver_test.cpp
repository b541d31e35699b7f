// CommandReceiver: from bytes on a transport to the loop's mailboxes, with the injected clock.
#include "exc/lcm/command_receiver.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "signed_messages.hpp"

namespace exc::lcm {
namespace {

class Receiver : public ::testing::Test {
 protected:
  Key key_ = Key::generate();
  InMemoryTransport bus_;
  std::int64_t fake_now_ = 5'000'000'000;
  CommandReceiver rx_{bus_, key_, ReceiverConfig{}, [this] { return fake_now_; }};
  std::int64_t daemon_time_ = 7'000'000;

  void SetUp() override { rx_.note_daemon_time(daemon_time_); }
  testing::Session session() const { return {rx_.session_id(), daemon_time_}; }

  void publish_task(const std::string& client, std::int64_t seq, std::int8_t kind,
                    std::vector<double> p = {}) {
    const exc::task_cmd_t m = testing::signed_task(key_, session(), client, seq, kind, std::move(p));
    ASSERT_TRUE(publish_message(bus_, kTaskChannel, m));
  }
  void publish_teleop(const std::string& client, std::int64_t seq, double a0) {
    exc::teleop_cmd_t m{};
    m.seq = seq;
    m.client_id = client;
    m.mode = exc::teleop_cmd_t::MODE_JOINT;
    m.axes[0] = a0;
    m.deadman = true;
    m.session_id = rx_.session_id();
    m.daemon_time_ns = daemon_time_;
    sign(key_, kTeleopChannel, m);
    ASSERT_TRUE(publish_message(bus_, kTeleopChannel, m));
  }
};

TEST_F(Receiver, DeliversEnableThenNewestTeleopStampedWithReceiveTime) {
  publish_task("A", 1, exc::task_cmd_t::KIND_ENABLE);
  publish_teleop("A", 1, 0.1);
  publish_teleop("A", 2, 0.2);
  publish_teleop("A", 3, 0.3);
  ASSERT_EQ(rx_.poll(0), 4);
  TaskCommand task;
  ASSERT_TRUE(rx_.try_read(task));
  EXPECT_EQ(task.kind, TaskKind::kEnable);
  EXPECT_EQ(task.receive_time_ns, fake_now_);
  EXPECT_FALSE(rx_.try_read(task));
  TeleopCommand t;
  ASSERT_TRUE(rx_.try_read(t));
  EXPECT_EQ(t.seq, 3);  // superseded samples are skipped: the loop wants the newest
  EXPECT_DOUBLE_EQ(t.axes[0], 0.3);
  EXPECT_EQ(t.receive_time_ns, fake_now_);
  EXPECT_FALSE(rx_.try_read(t));
}

TEST_F(Receiver, TasksQueueInOrderAndOverflowIsCounted) {
  publish_task("A", 1, exc::task_cmd_t::KIND_ENABLE);
  for (int i = 0; i < 20; ++i)
    publish_task("A", 2 + i, exc::task_cmd_t::KIND_DIG, {5.0, -1.0, 0.1 * (i + 1)});
  rx_.poll(0);
  TaskCommand t;
  ASSERT_TRUE(rx_.try_read(t));
  EXPECT_EQ(t.kind, TaskKind::kEnable);
  int n = 0;
  while (rx_.try_read(t)) {
    EXPECT_EQ(t.kind, TaskKind::kDig);
    EXPECT_EQ(t.num_params, 3);
    EXPECT_NEAR(t.params[2], 0.1 * (n + 1), 1e-12);
    ++n;
  }
  EXPECT_EQ(n, static_cast<int>(CommandReceiver::kTaskQueueCapacity) - 1);
  const auto c = rx_.counts();
  EXPECT_EQ(c.task_queue_full, 21u - CommandReceiver::kTaskQueueCapacity);
  EXPECT_EQ(c.gate.accepted_task, 21u);
}

TEST_F(Receiver, GarbageAndUnsignedAreCountedAndNotDelivered) {
  const std::vector<std::uint8_t> garbage{0xde, 0xad};
  bus_.publish(kTeleopChannel, garbage);
  exc::teleop_cmd_t unsigned_cmd{};
  unsigned_cmd.seq = 1;
  unsigned_cmd.client_id = "A";
  unsigned_cmd.mode = exc::teleop_cmd_t::MODE_JOINT;
  publish_message(bus_, kTeleopChannel, unsigned_cmd);
  rx_.poll(0);
  TeleopCommand t;
  EXPECT_FALSE(rx_.try_read(t));
  const auto c = rx_.counts();
  EXPECT_EQ(c.gate.of(DropReason::kMalformed), 1u);
  EXPECT_EQ(c.gate.of(DropReason::kUnsigned), 1u);
}

TEST_F(Receiver, MacIsCheckedOverTheBytesAsReceived) {
  // Item 5: a changed NUL terminator decodes to the same fields; it must still be a bad MAC.
  publish_task("A", 1, exc::task_cmd_t::KIND_ENABLE);
  exc::teleop_cmd_t m{};
  m.seq = 2;
  m.client_id = "A";
  m.session_id = rx_.session_id();
  m.daemon_time_ns = daemon_time_;
  m.mode = exc::teleop_cmd_t::MODE_JOINT;
  m.deadman = true;
  sign(key_, kTeleopChannel, m);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  bytes[8 + 8 + 4 + 1] = 0x7f;  // client_id "A": fingerprint, seq, length, 'A', then its NUL
  bus_.publish(kTeleopChannel, bytes);
  rx_.poll(0);
  TeleopCommand t;
  EXPECT_FALSE(rx_.try_read(t));
  EXPECT_EQ(rx_.counts().gate.of(DropReason::kBadMac), 1u);
}

TEST(ReceiverKeys, RemovingAStationsKeyFileRevokesIt) {
  // Item 4: per-client keys, revocable by removing the file (re-read by the receiver).
  std::string tmpl = (std::filesystem::temp_directory_path() / "exc_receiver_keys_XXXXXX").string();
  ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
  const std::string dir = tmpl;
  const Key ka = Key::generate(), kb = Key::generate();
  std::string err;
  ASSERT_TRUE(write_key_file(dir + "/A.key", ka, err)) << err;
  ASSERT_TRUE(write_key_file(dir + "/B.key", kb, err)) << err;
  auto ring = load_keys(dir, err);
  ASSERT_TRUE(ring) << err;
  InMemoryTransport bus;
  ReceiverConfig config;
  config.key_path = dir;
  CommandReceiver rx(bus, *ring, config, [] { return std::int64_t{1'000'000'000}; });
  rx.note_daemon_time(5'000'000);
  const testing::Session s{rx.session_id(), 5'000'000};
  auto send = [&](const Key& k, const std::string& client, std::int64_t seq) {
    publish_message(bus, kTaskChannel, testing::signed_task(k, s, client, seq, exc::task_cmd_t::KIND_CANCEL));
    rx.poll(0);
  };
  send(kb, "B", 1);
  EXPECT_EQ(rx.counts().gate.accepted_task, 1u);
  ASSERT_EQ(std::remove((dir + "/B.key").c_str()), 0);
  EXPECT_TRUE(rx.reload_keys());
  send(kb, "B", 2);
  EXPECT_EQ(rx.counts().gate.of(DropReason::kUnknownClient), 1u);
  send(ka, "A", 1);  // the other station is unaffected
  EXPECT_EQ(rx.counts().gate.accepted_task, 2u);
  ASSERT_EQ(std::remove((dir + "/A.key").c_str()), 0);
  EXPECT_FALSE(rx.reload_keys());  // nothing left: fail closed
  send(ka, "A", 2);
  EXPECT_EQ(rx.counts().gate.of(DropReason::kUnknownClient), 2u);
  EXPECT_EQ(rx.counts().key_reload_failures, 1u);
  ::rmdir(dir.c_str());
}

TEST(ReceiverThread, DeliversOverMemqFromAnotherThread) {
  const Key key = Key::generate();
  LcmTransport lcm("memq://");
  CommandReceiver rx(lcm, key);
  rx.note_daemon_time(1000);
  rx.start();
  exc::task_cmd_t en{};
  en.seq = 1;
  en.client_id = "A";
  en.session_id = rx.session_id();
  en.daemon_time_ns = 1000;
  en.kind = exc::task_cmd_t::KIND_ENABLE;
  sign(key, kTaskChannel, en);
  const auto start = monotonic_now_ns();
  ASSERT_TRUE(publish_message(lcm, kTaskChannel, en));
  TaskCommand t;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  bool got = false;
  while (!(got = rx.try_read(t)) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  rx.stop();
  ASSERT_TRUE(got);
  EXPECT_EQ(t.kind, TaskKind::kEnable);
  EXPECT_GE(t.receive_time_ns, start);  // real CLOCK_MONOTONIC stamp
  EXPECT_LE(t.receive_time_ns, monotonic_now_ns());
}

TEST(ReceiverLifetime, TransportPumpedAfterReceiverIsGoneIgnoresCommands) {
  const Key key = Key::generate();
  InMemoryTransport bus;
  { CommandReceiver rx(bus, key); }
  exc::task_cmd_t en{};
  en.seq = 1;
  en.client_id = "A";
  en.kind = exc::task_cmd_t::KIND_ENABLE;
  sign(key, kTaskChannel, en);
  publish_message(bus, kTaskChannel, en);
  EXPECT_EQ(bus.handle(0), 1);  // delivered to the dead receiver's handler, which does nothing
  EXPECT_EQ(bus.handler_exceptions(), 0u);
}

}  // namespace
}  // namespace exc::lcm
