// The stations' DaemonSession (exc-teleop's, the calibration tools'): nothing is stamped before
// EXC_STATE, every command carries the session id and the newest daemon time heard, and seq stays ahead and
// within the gate's bound.
#include "exc/lcm/daemon_session.hpp"

#include <gtest/gtest.h>

#include "exc/lcm/command_gate.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace exc::lcm {
namespace {

exc::arm_state_t state(std::int64_t session, std::int64_t time_ns) {
  exc::arm_state_t m{};
  m.session_id = session;
  m.time_ns = time_ns;
  return m;
}

TEST(DaemonSession, StampsNothingBeforeTheDaemonIsHeard) {
  DaemonSession s;
  exc::teleop_cmd_t m{};
  m.seq = 17;
  EXPECT_FALSE(s.heard());
  EXPECT_FALSE(s.stamp(m));
  EXPECT_EQ(m.seq, 17);
  EXPECT_EQ(m.session_id, 0);
}

TEST(DaemonSession, EchoesSessionAndNewestDaemonTime) {
  DaemonSession s;
  s.on_state(state(42, 5'000'000'000));
  s.on_state(state(42, 5'010'000'000));
  s.on_state(state(42, 5'005'000'000));  // reordered datagram: not older than what we had
  exc::teleop_cmd_t m{};
  ASSERT_TRUE(s.stamp(m));
  EXPECT_EQ(m.session_id, 42);
  EXPECT_EQ(m.daemon_time_ns, 5'010'000'000);
  exc::task_cmd_t t{};
  ASSERT_TRUE(s.stamp(t));
  EXPECT_EQ(t.session_id, 42);
}

TEST(DaemonSession, SeqFromTheDaemonTimeStrictlyIncreasingAndWithinTheGatesBound) {
  DaemonSession s;
  s.on_state(state(42, 5'000'000'000));
  exc::teleop_cmd_t m{};
  ASSERT_TRUE(s.stamp(m));
  const std::int64_t first = m.seq;
  EXPECT_EQ(first, 5'000'001);  // daemon time in us + 1
  ASSERT_TRUE(s.stamp(m));
  EXPECT_EQ(m.seq, first + 1);
  EXPECT_LE(m.seq, 5'000'000'000 / 1000 + exc::lcm::CommandGate::kMaxSeqLeadUs);
  // A restarted client in the same session starts from a newer daemon time: still ahead.
  DaemonSession later;
  later.on_state(state(42, 5'100'000'000));
  exc::teleop_cmd_t n{};
  ASSERT_TRUE(later.stamp(n));
  EXPECT_GT(n.seq, m.seq);
}

TEST(DaemonSession, ARestartedDaemonIsANewSession) {
  DaemonSession s;
  s.on_state(state(42, 9'000'000'000));
  exc::teleop_cmd_t m{};
  ASSERT_TRUE(s.stamp(m));
  s.on_state(state(77, 1'000'000));  // new daemon: its clock may be far behind
  ASSERT_TRUE(s.stamp(m));
  EXPECT_EQ(m.session_id, 77);
  EXPECT_EQ(m.daemon_time_ns, 1'000'000);
  EXPECT_EQ(m.seq, 1'000 + 1);
}

}  // namespace
}  // namespace exc::lcm
