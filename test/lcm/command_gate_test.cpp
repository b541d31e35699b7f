// CommandGate: every drop reason and the one-controller rule, one behaviour per test.
#include "exc/lcm/command_gate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "exc/lcm/channels.hpp"
#include "signed_messages.hpp"

namespace exc::lcm {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class Gate : public ::testing::Test {
 protected:
  static constexpr std::int64_t kSession = 0x5e55'10'4d;
  Key key_ = Key::generate();
  CommandGate gate_{key_, GateConfig{1000 * kMs, 200 * kMs, kSession}};
  std::int64_t now_ = 1000 * kMs;  // local receive time, and the daemon time published

  void SetUp() override { gate_.note_daemon_time(now_); }
  testing::Session session() const { return {kSession, now_}; }

  exc::teleop_cmd_t teleop(const std::string& client, std::int64_t seq, bool signed_ = true) {
    exc::teleop_cmd_t m{};
    m.seq = seq;
    m.client_id = client;
    m.mode = exc::teleop_cmd_t::MODE_CARTESIAN;
    m.axes[0] = -0.25;
    m.axes[2] = 1.0;
    m.bucket_lock = true;
    m.deadman = true;
    m.session_id = kSession;
    m.daemon_time_ns = now_;
    if (signed_) sign(key_, kTeleopChannel, m);
    return m;
  }
  exc::task_cmd_t task(const std::string& client, std::int64_t seq, std::int8_t kind,
                       std::vector<double> p = {}) {
    return testing::signed_task(key_, session(), client, seq, kind, std::move(p));
  }
  std::optional<DropReason> send(const exc::teleop_cmd_t& m) {
    gate_.note_daemon_time(now_);
    TeleopCommand out;
    return gate_.check_teleop(kTeleopChannel, m, now_, out);
  }
  std::optional<DropReason> send(const exc::task_cmd_t& m) {
    gate_.note_daemon_time(now_);
    TaskCommand out;
    return gate_.check_task(kTaskChannel, m, now_, out);
  }
  void enable(const std::string& client, std::int64_t seq) {
    ASSERT_EQ(send(task(client, seq, exc::task_cmd_t::KIND_ENABLE)), std::nullopt);
  }
};

TEST_F(Gate, AcceptsSignedTeleopFromControllerAndTranslatesIt) {
  enable("A", 1);
  TeleopCommand out;
  ASSERT_EQ(gate_.check_teleop(kTeleopChannel, teleop("A", 5), now_, out), std::nullopt);
  EXPECT_EQ(out.seq, 5);
  EXPECT_EQ(out.client.view(), "A");
  EXPECT_EQ(out.mode, TeleopMode::kCartesian);
  EXPECT_DOUBLE_EQ(out.axes[0], -0.25);
  EXPECT_DOUBLE_EQ(out.axes[2], 1.0);
  EXPECT_TRUE(out.bucket_lock);
  EXPECT_TRUE(out.deadman);
  EXPECT_EQ(out.receive_time_ns, now_);
  EXPECT_EQ(gate_.counts().accepted_teleop, 1u);
}

TEST_F(Gate, DropsUnsigned) {
  enable("A", 1);
  EXPECT_EQ(send(teleop("A", 2, false)), DropReason::kUnsigned);
  EXPECT_EQ(gate_.counts().of(DropReason::kUnsigned), 1u);
}

TEST_F(Gate, DropsBadMacWrongKeyAndWrongChannel) {
  enable("A", 1);
  auto m = teleop("A", 2);
  m.axes[1] = 0.9;  // tampered after signing
  EXPECT_EQ(send(m), DropReason::kBadMac);
  auto other = teleop("A", 3, false);
  sign(Key::generate(), kTeleopChannel, other);
  EXPECT_EQ(send(other), DropReason::kBadMac);
  auto wrong_channel = teleop("A", 4, false);
  sign(key_, "EXC_TELEOP_OTHER", wrong_channel);
  EXPECT_EQ(send(wrong_channel), DropReason::kBadMac);
  EXPECT_EQ(gate_.counts().of(DropReason::kBadMac), 3u);
  EXPECT_EQ(gate_.counts().accepted_teleop, 0u);
}

TEST_F(Gate, DropsExactReplay) {
  enable("A", 1);
  const auto m = teleop("A", 10);
  EXPECT_EQ(send(m), std::nullopt);
  EXPECT_EQ(send(m), DropReason::kReplayed);
  EXPECT_EQ(gate_.counts().of(DropReason::kReplayed), 1u);
}

TEST_F(Gate, DropsOutOfOrderAndStaleBySeq) {
  enable("A", 1);
  const auto older = teleop("A", 10);
  const auto newer = teleop("A", 11);
  EXPECT_EQ(send(newer), std::nullopt);
  EXPECT_EQ(send(older), DropReason::kOutOfOrder);
  for (std::int64_t s = 12; s < 20; ++s) ASSERT_EQ(send(teleop("A", s)), std::nullopt);
  EXPECT_EQ(send(newer), DropReason::kOutOfOrder);  // a captured, long-superseded command
  EXPECT_EQ(gate_.counts().of(DropReason::kOutOfOrder), 2u);
}

TEST_F(Gate, SeqSpacesArePerChannel) {
  // Teleop and task streams are independent, so one does not make the other look stale.
  enable("A", 100);
  EXPECT_EQ(send(teleop("A", 5)), std::nullopt);
  EXPECT_EQ(send(task("A", 101, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);
}

TEST_F(Gate, DropsMalformedAfterAuthentication) {
  enable("A", 1);
  auto m = teleop("A", 2, false);
  m.axes[1] = 1.5;
  sign(key_, kTeleopChannel, m);
  EXPECT_EQ(send(m), DropReason::kMalformed);
  auto nan = teleop("A", 3, false);
  nan.axes[0] = std::nan("");
  sign(key_, kTeleopChannel, nan);
  EXPECT_EQ(send(nan), DropReason::kMalformed);
  EXPECT_EQ(send(task("A", 4, exc::task_cmd_t::KIND_DIG, {1.0, 2.0})), DropReason::kMalformed);
  EXPECT_EQ(send(task("A", 5, exc::task_cmd_t::KIND_DIG, {1.0, 2.0, -0.5})), DropReason::kMalformed);
  EXPECT_EQ(send(task("A", 6, 42)), DropReason::kMalformed);
  EXPECT_EQ(send(task("", 7, exc::task_cmd_t::KIND_ENABLE)), DropReason::kMalformed);
  EXPECT_EQ(send(task("A", 8, exc::task_cmd_t::KIND_TRAJECTORY, {0, 0, 0, 0, 0, 1, 1, 1})),
            DropReason::kMalformed);  // times not increasing
  EXPECT_EQ(gate_.counts().of(DropReason::kMalformed), 7u);
}

TEST_F(Gate, TeleopNeedsControl) {
  EXPECT_EQ(send(teleop("A", 1)), DropReason::kNotController);
  EXPECT_EQ(gate_.controller(now_), std::nullopt);
}

TEST_F(Gate, SecondClientRefusedWhileFirstHoldsControl) {
  enable("A", 1);
  EXPECT_EQ(send(task("B", 1, exc::task_cmd_t::KIND_ENABLE)), DropReason::kNotController);
  EXPECT_EQ(send(teleop("B", 2)), DropReason::kNotController);
  EXPECT_EQ(send(task("B", 3, exc::task_cmd_t::KIND_DIG, {6.0, -0.5, 0.8})), DropReason::kNotController);
  ASSERT_TRUE(gate_.controller(now_));
  EXPECT_EQ(gate_.controller(now_)->view(), "A");
  EXPECT_EQ(gate_.counts().of(DropReason::kNotController), 3u);
}

TEST_F(Gate, DisableReleasesControl) {
  enable("A", 1);
  EXPECT_EQ(send(task("A", 2, exc::task_cmd_t::KIND_DISABLE)), std::nullopt);
  EXPECT_EQ(gate_.controller(now_), std::nullopt);
  EXPECT_EQ(send(teleop("A", 3)), DropReason::kNotController);
  enable("B", 1);
  EXPECT_EQ(gate_.controller(now_)->view(), "B");
}

TEST_F(Gate, StopsFromAnyAuthenticatedClientPassButKeepOwnership) {
  enable("A", 1);
  EXPECT_EQ(send(task("B", 1, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);
  EXPECT_EQ(send(task("B", 2, exc::task_cmd_t::KIND_DISABLE)), std::nullopt);
  EXPECT_EQ(gate_.controller(now_)->view(), "A");
}

TEST_F(Gate, ControlLapsesAfterTimeoutAndActivityRefreshesIt) {
  enable("A", 1);
  now_ += 900 * kMs;
  EXPECT_EQ(send(teleop("A", 2)), std::nullopt);  // refreshes
  now_ += 900 * kMs;
  EXPECT_EQ(send(teleop("A", 3)), std::nullopt);
  now_ += 1001 * kMs;
  EXPECT_EQ(gate_.controller(now_), std::nullopt);
  EXPECT_EQ(send(teleop("A", 4)), DropReason::kNotController);
  enable("B", 1);  // free again
}

TEST_F(Gate, RefusedCommandStillBurnsItsSeq) {
  // B's authentic enable is refused while A holds control; replaying it once A is gone must fail.
  enable("A", 1);
  const auto b_enable = task("B", 1, exc::task_cmd_t::KIND_ENABLE);
  EXPECT_EQ(send(b_enable), DropReason::kNotController);
  ASSERT_EQ(send(task("A", 2, exc::task_cmd_t::KIND_DISABLE)), std::nullopt);
  EXPECT_EQ(send(b_enable), DropReason::kReplayed);
}

TEST_F(Gate, ClientTableIsBounded) {
  for (std::size_t i = 0; i < CommandGate::kMaxClients; ++i) {
    send(task("c" + std::to_string(i), 1, exc::task_cmd_t::KIND_CANCEL));
  }
  EXPECT_EQ(send(task("late", 1, exc::task_cmd_t::KIND_CANCEL)), DropReason::kTooManyClients);
  EXPECT_EQ(send(task("c0", 2, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);  // known ones still work
}

TEST_F(Gate, UnsignedCommandsDoNotTouchState) {
  auto m = task("A", 50, exc::task_cmd_t::KIND_ENABLE);
  m.auth = exc::task_cmd_t::AUTH_NONE;
  EXPECT_EQ(send(m), DropReason::kUnsigned);
  EXPECT_EQ(gate_.controller(now_), std::nullopt);
  enable("A", 1);  // seq 50 was not recorded
}

// ---- session, staleness, per-client keys, seq bound, eviction, control client ---------------

TEST_F(Gate, ReplayIntoAnotherSessionIsDropped) {
  // Item 1: what a recorder captured from this daemon, played to the next one (new session).
  const auto en = task("A", 1, exc::task_cmd_t::KIND_ENABLE);
  const auto go = teleop("A", 2);
  ASSERT_EQ(send(en), std::nullopt);
  ASSERT_EQ(send(go), std::nullopt);
  CommandGate restarted{key_, GateConfig{1000 * kMs, 200 * kMs}};  // random session, as at start
  ASSERT_NE(restarted.session_id(), kSession);
  ASSERT_NE(restarted.session_id(), 0);
  restarted.note_daemon_time(now_);
  TaskCommand t;
  TeleopCommand c;
  EXPECT_EQ(restarted.check_task(kTaskChannel, en, now_, t), DropReason::kWrongSession);
  EXPECT_EQ(restarted.check_teleop(kTeleopChannel, go, now_, c), DropReason::kWrongSession);
  EXPECT_EQ(restarted.counts().of(DropReason::kWrongSession), 2u);
  EXPECT_EQ(restarted.controller(now_), std::nullopt);
}

TEST_F(Gate, ChangedSessionIdBreaksTheMac) {
  enable("A", 1);
  auto m = teleop("A", 2);
  m.session_id = kSession + 1;  // the session id is covered by the MAC
  EXPECT_EQ(send(m), DropReason::kBadMac);
}

TEST_F(Gate, CommandHeldBackLongerThanTheTeleopTimeoutIsStale) {
  // Item 2: a signed sample held back and delivered 3 s later (daemon time moved on).
  enable("A", 1);
  const auto held = teleop("A", 2);
  now_ += 200 * kMs;
  EXPECT_EQ(send(teleop("A", 3)), std::nullopt);  // a fresh one is fine
  const auto just_in_time = teleop("A", 4);
  now_ += 200 * kMs;  // exactly max_age old: still accepted
  EXPECT_EQ(send(just_in_time), std::nullopt);
  now_ += 2600 * kMs;
  EXPECT_EQ(send(held), DropReason::kStale);
  auto late = teleop("A", 5);
  now_ += 201 * kMs;
  EXPECT_EQ(send(late), DropReason::kStale);
  EXPECT_EQ(gate_.counts().of(DropReason::kStale), 2u);
}

TEST_F(Gate, EchoOfADaemonTimeNotYetPublishedIsStale) {
  enable("A", 1);
  auto m = teleop("A", 2, false);
  m.daemon_time_ns = now_ + 1;
  sign(key_, kTeleopChannel, m);
  EXPECT_EQ(send(m), DropReason::kStale);
}

TEST_F(Gate, NothingIsAcceptedBeforeTheDaemonPublishedState) {
  CommandGate fresh{key_, GateConfig{1000 * kMs, 200 * kMs, kSession}};  // no note_daemon_time yet
  TaskCommand t;
  EXPECT_EQ(fresh.check_task(kTaskChannel, task("A", 1, exc::task_cmd_t::KIND_ENABLE), now_, t),
            DropReason::kStale);
}

TEST_F(Gate, SeqFarAheadOfTheDaemonTimeIsRefusedAndDoesNotLockTheClientOut) {
  // Item 4: one authentic message with seq ~ INT64_MAX used to lock its client id out.
  enable("A", 1);
  const std::int64_t bound = now_ / 1000 + CommandGate::kMaxSeqLeadUs;
  EXPECT_EQ(send(teleop("A", std::numeric_limits<std::int64_t>::max())), DropReason::kSeqJump);
  EXPECT_EQ(send(teleop("A", bound + 1)), DropReason::kSeqJump);
  EXPECT_EQ(send(teleop("A", 2)), std::nullopt);  // not recorded: the client goes on
  EXPECT_EQ(send(teleop("A", bound)), std::nullopt);
  EXPECT_EQ(gate_.counts().of(DropReason::kSeqJump), 2u);
}

TEST(GateKeys, PerClientKeysBindTheClientId) {
  // Item 4: with a key per operator station, B's key cannot sign as A, and a removed (or never
  // issued) station's key is refused.
  constexpr std::int64_t kNow = 1'000'000'000;
  const Key ka = Key::generate(), kb = Key::generate();
  KeyRing ring;
  ring.add("A", ka);
  ring.add("B", kb);
  CommandGate gate{ring, GateConfig{5'000'000'000, 200'000'000, 9}};
  gate.note_daemon_time(kNow);
  const testing::Session s{9, kNow};
  TaskCommand out;
  EXPECT_EQ(gate.check_task(kTaskChannel, testing::signed_task(kb, s, "A", 1, exc::task_cmd_t::KIND_ENABLE),
                            kNow, out),
            DropReason::kBadMac);
  EXPECT_EQ(gate.check_task(kTaskChannel, testing::signed_task(kb, s, "C", 1, exc::task_cmd_t::KIND_ENABLE),
                            kNow, out),
            DropReason::kUnknownClient);
  EXPECT_EQ(gate.check_task(kTaskChannel, testing::signed_task(ka, s, "A", 2, exc::task_cmd_t::KIND_ENABLE),
                            kNow, out),
            std::nullopt);
  EXPECT_EQ(gate.check_task(kTaskChannel, testing::signed_task(kb, s, "B", 1, exc::task_cmd_t::KIND_CANCEL),
                            kNow, out),
            std::nullopt);
  EXPECT_EQ(gate.counts().of(DropReason::kUnknownClient), 1u);
}

TEST_F(Gate, FullClientTableEvictsAClientWhoseCommandsAreAllStale) {
  // Item 5: the 17th client used to be refused until a restart.
  for (std::size_t i = 0; i < CommandGate::kMaxClients; ++i) {
    ASSERT_EQ(send(task("c" + std::to_string(i), 1, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);
  }
  const auto c0_old = task("c0", 2, exc::task_cmd_t::KIND_CANCEL);
  EXPECT_EQ(send(task("late", 1, exc::task_cmd_t::KIND_CANCEL)), DropReason::kTooManyClients);
  now_ += 201 * kMs;  // every recorded command is now older than max_age
  EXPECT_EQ(send(task("late", 2, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);
  EXPECT_EQ(send(c0_old), DropReason::kStale);  // what the evicted entry guarded stays refused
}

TEST_F(Gate, TheControllerIsNeverEvicted) {
  enable("c0", 1);
  for (std::size_t i = 1; i < CommandGate::kMaxClients; ++i) {
    ASSERT_EQ(send(task("c" + std::to_string(i), 1, exc::task_cmd_t::KIND_CANCEL)), std::nullopt);
  }
  now_ += 150 * kMs;
  ASSERT_EQ(send(teleop("c0", 2)), std::nullopt);  // keeps control
  now_ += 100 * kMs;
  for (std::size_t i = 0; i + 1 < CommandGate::kMaxClients; ++i) {
    ASSERT_EQ(send(task("n" + std::to_string(i), 1, exc::task_cmd_t::KIND_CANCEL)), std::nullopt) << i;
  }
  EXPECT_EQ(send(task("one-more", 1, exc::task_cmd_t::KIND_CANCEL)), DropReason::kTooManyClients);
  EXPECT_EQ(gate_.controller(now_)->view(), "c0");
}

TEST_F(Gate, TaskCommandsNameTheClientInControlNotTheSender) {
  // Item 5: EXC_TASK_STATUS.control_client comes from here.
  enable("A", 1);
  TaskCommand out;
  gate_.note_daemon_time(now_);
  ASSERT_EQ(gate_.check_task(kTaskChannel, task("B", 1, exc::task_cmd_t::KIND_CANCEL), now_, out),
            std::nullopt);
  EXPECT_EQ(out.client.view(), "B");
  EXPECT_EQ(out.control_client.view(), "A");
  ASSERT_EQ(gate_.check_task(kTaskChannel, task("A", 2, exc::task_cmd_t::KIND_DISABLE), now_, out),
            std::nullopt);
  EXPECT_TRUE(out.control_client.empty());
}

TEST_F(Gate, ControlEpochChangesWithTheHolderOnly) {
  // Item 3's input: the supervisor disengages when the epoch changes.
  TaskCommand t;
  gate_.note_daemon_time(now_);
  ASSERT_EQ(gate_.check_task(kTaskChannel, task("A", 1, exc::task_cmd_t::KIND_ENABLE), now_, t),
            std::nullopt);
  const auto a_epoch = t.control_epoch;
  ASSERT_EQ(gate_.check_task(kTaskChannel, task("A", 2, exc::task_cmd_t::KIND_ENABLE), now_, t),
            std::nullopt);
  EXPECT_EQ(t.control_epoch, a_epoch);  // A enabling again is no hand-over
  now_ += 1001 * kMs;                   // A's control lapses; B takes it
  gate_.note_daemon_time(now_);
  ASSERT_EQ(gate_.check_task(kTaskChannel, task("B", 1, exc::task_cmd_t::KIND_ENABLE), now_, t),
            std::nullopt);
  EXPECT_NE(t.control_epoch, a_epoch);
  TeleopCommand c;
  ASSERT_EQ(gate_.check_teleop(kTeleopChannel, teleop("B", 2), now_, c), std::nullopt);
  EXPECT_EQ(c.control_epoch, t.control_epoch);
}

TEST_F(Gate, GapsInTheControllersTeleopSeqAreCountedAsLost) {
  // Item 6: what can be counted of what the network lost.
  enable("A", 1);
  ASSERT_EQ(send(teleop("A", 10)), std::nullopt);
  ASSERT_EQ(send(teleop("A", 11)), std::nullopt);
  ASSERT_EQ(send(teleop("A", 15)), std::nullopt);
  EXPECT_EQ(gate_.counts().lost_teleop, 3u);
}

TEST(GateDropReasons, EachReasonHasItsOwnName) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < kDropReasonCount; ++i) names.insert(to_string(static_cast<DropReason>(i)));
  EXPECT_EQ(names.size(), kDropReasonCount);
  EXPECT_EQ(names.count("unknown"), 0u);
}

}  // namespace
}  // namespace exc::lcm
