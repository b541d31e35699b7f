// CommandGate: every drop reason and the one-controller rule, one behaviour per test.
#include "exc/lcm/command_gate.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "exc/lcm/channels.hpp"
#include "signed_messages.hpp"

namespace exc::lcm {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class Gate : public ::testing::Test {
 protected:
  Key key_ = Key::generate();
  CommandGate gate_{key_, GateConfig{1000 * kMs}};
  std::int64_t now_ = 1000 * kMs;

  exc::teleop_cmd_t teleop(const std::string& client, std::int64_t seq, bool signed_ = true) {
    exc::teleop_cmd_t m{};
    m.seq = seq;
    m.client_id = client;
    m.mode = exc::teleop_cmd_t::MODE_CARTESIAN;
    m.axes[0] = -0.25;
    m.axes[2] = 1.0;
    m.bucket_lock = true;
    m.deadman = true;
    if (signed_) sign(key_, kTeleopChannel, m);
    return m;
  }
  exc::task_cmd_t task(const std::string& client, std::int64_t seq, std::int8_t kind,
                       std::vector<double> p = {}) {
    return testing::signed_task(key_, client, seq, kind, std::move(p));
  }
  std::optional<DropReason> send(const exc::teleop_cmd_t& m) {
    TeleopCommand out;
    return gate_.check_teleop(kTeleopChannel, m, now_, out);
  }
  std::optional<DropReason> send(const exc::task_cmd_t& m) {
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

}  // namespace
}  // namespace exc::lcm
