// StatePublisher: snapshots handed over by the "loop" come out as LCM messages.
#include "exc/lcm/state_publisher.hpp"

#include "exc/lcm/command_gate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

namespace exc::lcm {
namespace {

template <class Pred>
bool wait_for(Pred pred, int ms = 2000) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(StatePublisher, PublishesEverySnapshotInOrder) {
  LcmTransport lcm("memq://");
  std::vector<exc::arm_state_t> got;
  subscribe_message<exc::arm_state_t>(lcm, kStateChannel,
                                      [&](const exc::arm_state_t& m) { got.push_back(m); });
  StatePublisher pub(lcm);
  pub.start();
  ArmStateSnapshot s;
  s.mode = exc::arm_state_t::MODE_DIG;
  s.set_fault_text("none");
  for (int i = 1; i <= 20; ++i) {
    s.seq = i;
    s.theta[1] = 0.01 * i;
    // The thread took the previous snapshot, so nothing is overwritten (timing-independent: we
    // wait for it rather than assume it keeps up with a 10 ms period on a loaded machine).
    EXPECT_TRUE(pub.try_publish(s));
    ASSERT_TRUE(wait_for([&] { return pub.counts().state_published == static_cast<std::uint64_t>(i); }));
  }
  pub.stop();
  while (lcm.handle(0) > 0) {
  }
  ASSERT_EQ(got.size(), 20u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].seq, static_cast<std::int64_t>(i + 1));
    EXPECT_DOUBLE_EQ(got[i].theta[1], 0.01 * static_cast<double>(i + 1));
    EXPECT_EQ(got[i].mode, +exc::arm_state_t::MODE_DIG);
    EXPECT_EQ(got[i].fault_text, "none");
  }
  EXPECT_EQ(pub.counts().skipped, 0u);
}

TEST(StatePublisher, BurstKeepsOrderAndNewestAndCountsSkips) {
  LcmTransport lcm("memq://");
  std::vector<std::int64_t> seqs;
  subscribe_message<exc::arm_state_t>(lcm, kStateChannel,
                                      [&](const exc::arm_state_t& m) { seqs.push_back(m.seq); });
  StatePublisher pub(lcm);
  pub.start();
  ArmStateSnapshot s;
  for (int i = 1; i <= 1000; ++i) {  // far faster than the thread publishes
    s.seq = i;
    pub.try_publish(s);
  }
  ASSERT_TRUE(wait_for([&] { return pub.counts().state_published + pub.counts().skipped == 1000; }));
  pub.stop();
  while (lcm.handle(0) > 0) {
  }
  ASSERT_FALSE(seqs.empty());
  EXPECT_EQ(seqs.back(), 1000);  // the newest always goes out
  EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
  EXPECT_EQ(seqs.size() + pub.counts().skipped, 1000u);
}

TEST(StatePublisher, FaultTextIsTruncatedNotOverrun) {
  ArmStateSnapshot s;
  s.set_fault_text(std::string(200, 'x'));
  exc::arm_state_t m;
  to_lcm(s, m);
  EXPECT_EQ(m.fault_text.size(), 63u);
}

// The one decoded arm state: every field of arm_state_t survives the decode and the way back
// (what the calibration tools, exc-teleop and exc-bench read is what the daemon published).
TEST(ArmStateSnapshot, FromLcmDecodesEveryFieldAndToLcmGivesTheSameMessage) {
  exc::arm_state_t m{};
  m.time_ns = 123'456'789'012;
  m.seq = 77;
  m.session_id = 0x1234'5678'9abc;
  for (int j = 0; j < 3; ++j) {
    m.theta[j] = 0.1 * (j + 1);
    m.omega[j] = -0.2 * (j + 1);
    m.duty[j] = 0.05 * (j + 1);
  }
  for (int k = 0; k < 4; ++k) {
    m.phi[k] = 0.3 * (k + 1);
    m.sensor_health[k] = static_cast<std::int8_t>(k);
    m.sensor_age_s[k] = 0.01 * (k + 1);
  }
  m.stick_end_x = 4.5;
  m.stick_end_z = -1.25;
  m.tip_x = 5.75;
  m.tip_z = -2.5;
  m.bucket_angle = -0.7;
  m.mode = exc::arm_state_t::MODE_CALIBRATION;
  m.enabled = true;
  m.bucket_lock = true;
  m.fault_code = 26;
  m.fault_text = "sticks not centred";
  m.cycle_time_s = 0.0012;
  m.jitter_s = 0.0003;
  m.overrun_count = 5;
  m.plc_state = 1;
  m.plc_flags = 4;
  m.commands_dropped = 9;
  m.dropped_malformed = 1;
  m.dropped_unsigned = 2;
  m.dropped_bad_mac = 3;
  m.dropped_unknown_client = 4;
  m.dropped_wrong_session = 5;
  m.dropped_stale = 6;
  m.dropped_replayed = 7;
  m.dropped_out_of_order = 8;
  m.dropped_seq_jump = 9;
  m.dropped_not_controller = 10;
  m.dropped_too_many_clients = 11;
  m.dropped_queue_full = 12;
  m.commands_lost = 13;
  m.receive_buffer_drops = 14;
  for (int i = 0; i < 6; ++i) m.lateness_histogram[i] = 100 + i;
  m.lateness_max_s = 0.004;
  m.arrival_to_command_s = 0.0021;
  m.sensor_to_command_s = 0.0031;
  m.lateness_p99_s = 0.0005;
  m.compute_p99_s = 0.0006;
  m.arrival_to_command_p99_s = 0.0025;
  m.sensor_to_command_p99_s = 0.0035;

  const ArmStateSnapshot s = from_lcm(m);
  EXPECT_EQ(s.time_ns, m.time_ns);
  EXPECT_EQ(s.theta[2], m.theta[2]);
  EXPECT_EQ(s.phi[3], m.phi[3]);
  EXPECT_EQ(s.tip_z, m.tip_z);
  EXPECT_EQ(s.mode, m.mode);
  EXPECT_EQ(s.fault_text_view(), m.fault_text);
  EXPECT_EQ(s.dropped_by_reason[10], m.dropped_too_many_clients);
  EXPECT_EQ(s.sensor_to_command_p99_s, m.sensor_to_command_p99_s);
  // Every field, by the encoded bytes: the message rebuilt from the snapshot is the same message.
  exc::arm_state_t back;
  to_lcm(s, back);
  std::vector<std::uint8_t> a(static_cast<std::size_t>(m.getEncodedSize()));
  std::vector<std::uint8_t> b(static_cast<std::size_t>(back.getEncodedSize()));
  ASSERT_EQ(a.size(), b.size());
  m.encode(a.data(), 0, static_cast<int>(a.size()));
  back.encode(b.data(), 0, static_cast<int>(b.size()));
  EXPECT_EQ(a, b);
}

TEST(StatePublisher, TaskStatusOnChangeAndAtFiveHertz) {
  InMemoryTransport bus;
  PublisherConfig cfg;
  cfg.status_period_ns = 50'000'000;  // 20 Hz to keep the test short; the default is 5 Hz
  StatePublisher pub(bus, cfg);
  pub.start();
  TaskStatusSnapshot st;
  st.control_client.assign("A");
  st.state = exc::task_status_t::STATE_RUNNING;
  st.set_message("digging");
  pub.try_publish(st);
  std::this_thread::sleep_for(std::chrono::milliseconds(180));
  pub.stop();
  std::vector<exc::task_status_t> got;
  subscribe_message<exc::task_status_t>(bus, kTaskStatusChannel,
                                        [&](const exc::task_status_t& m) { got.push_back(m); });
  bus.handle(0);
  // One on change plus a repeat every 50 ms: 4 in 180 ms, fewer only if the machine is so loaded
  // that wake-ups come late; never 1 (no repeat), never a flood.
  ASSERT_GE(got.size(), 2u);
  EXPECT_LE(got.size(), 5u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].seq, static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(got[i].control_client, "A");
    EXPECT_EQ(got[i].message, "digging");
    EXPECT_EQ(got[i].state, +exc::task_status_t::STATE_RUNNING);
  }
}

TEST(StatePublisher, TransportFailuresAreCounted) {
  InMemoryTransport bus;
  bus.set_fail_publish(true);
  StatePublisher pub(bus);
  pub.start();
  pub.try_publish(ArmStateSnapshot{});
  ASSERT_TRUE(wait_for([&] { return pub.counts().publish_failures >= 1; }));
  pub.stop();
  EXPECT_EQ(pub.counts().state_published, 0u);
}

TEST(StatePublisher, SlowReaderSkipsInsteadOfBlockingTheLoop) {
  InMemoryTransport bus;
  StatePublisher pub(bus);  // not started: nobody takes snapshots
  ArmStateSnapshot s;
  EXPECT_TRUE(pub.try_publish(s));
  EXPECT_FALSE(pub.try_publish(s));
  EXPECT_FALSE(pub.try_publish(s));
  EXPECT_EQ(pub.counts().skipped, 2u);
}

TEST(StateMessage, DropsByReasonSessionAndLossesGoOutByName) {
  // Item 6: EXC_STATE used to carry one total only.
  ArmStateSnapshot s;
  s.session_id = 1234;
  for (std::size_t i = 0; i < s.dropped_by_reason.size(); ++i)
    s.dropped_by_reason[i] = static_cast<std::int64_t>(100 + i);
  s.dropped_queue_full = 7;
  s.commands_lost = 8;
  s.receive_buffer_drops = 9;
  exc::arm_state_t m;
  to_lcm(s, m);
  EXPECT_EQ(m.session_id, 1234);
  EXPECT_EQ(m.dropped_malformed, 100 + static_cast<int>(DropReason::kMalformed));
  EXPECT_EQ(m.dropped_unsigned, 100 + static_cast<int>(DropReason::kUnsigned));
  EXPECT_EQ(m.dropped_bad_mac, 100 + static_cast<int>(DropReason::kBadMac));
  EXPECT_EQ(m.dropped_unknown_client, 100 + static_cast<int>(DropReason::kUnknownClient));
  EXPECT_EQ(m.dropped_wrong_session, 100 + static_cast<int>(DropReason::kWrongSession));
  EXPECT_EQ(m.dropped_stale, 100 + static_cast<int>(DropReason::kStale));
  EXPECT_EQ(m.dropped_replayed, 100 + static_cast<int>(DropReason::kReplayed));
  EXPECT_EQ(m.dropped_out_of_order, 100 + static_cast<int>(DropReason::kOutOfOrder));
  EXPECT_EQ(m.dropped_seq_jump, 100 + static_cast<int>(DropReason::kSeqJump));
  EXPECT_EQ(m.dropped_not_controller, 100 + static_cast<int>(DropReason::kNotController));
  EXPECT_EQ(m.dropped_too_many_clients, 100 + static_cast<int>(DropReason::kTooManyClients));
  EXPECT_EQ(m.dropped_queue_full, 7);
  EXPECT_EQ(m.commands_lost, 8);
  EXPECT_EQ(m.receive_buffer_drops, 9);
}

TEST(StateMessage, TheLoopsRealTimeFiguresGoOutByName) {
  ArmStateSnapshot s;
  s.overrun_count = 3;
  s.jitter_s = 0.031;
  s.lateness_histogram = {10, 5, 4, 3, 2, 1};
  s.lateness_max_s = 0.0312;
  s.arrival_to_command_s = 0.0004;
  s.sensor_to_command_s = 0.009;
  s.lateness_p99_s = 0.0002;
  s.compute_p99_s = 0.00004;
  s.arrival_to_command_p99_s = 0.0008;
  s.sensor_to_command_p99_s = 0.0095;
  exc::arm_state_t m;
  to_lcm(s, m);
  EXPECT_EQ(m.overrun_count, 3);
  EXPECT_EQ(m.jitter_s, 0.031);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(m.lateness_histogram[i], s.lateness_histogram[i]);
  EXPECT_EQ(m.lateness_max_s, 0.0312);
  EXPECT_EQ(m.arrival_to_command_s, 0.0004);
  EXPECT_EQ(m.sensor_to_command_s, 0.009);
  EXPECT_EQ(m.lateness_p99_s, 0.0002);
  EXPECT_EQ(m.compute_p99_s, 0.00004);
  EXPECT_EQ(m.arrival_to_command_p99_s, 0.0008);
  EXPECT_EQ(m.sensor_to_command_p99_s, 0.0095);
}

}  // namespace
}  // namespace exc::lcm
