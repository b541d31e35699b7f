// Pre-decode validation of received commands (wire_check.hpp): every hostile length field of
// teleop_cmd_t and task_cmd_t is refused with its reason before lcm-gen's decode() runs (which
// has undefined behaviour on some: fuzz_lcm_commands found client_id length INT32_MIN), and the
// daemon's receiver counts such a message as malformed and delivers nothing.
#include "exc/lcm/wire_check.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/transport.hpp"
#include "signed_messages.hpp"

namespace exc::lcm {
namespace {

// LCM's layout: 8-byte fingerprint, int64 seq, then client_id's int32 length (big-endian).
constexpr std::size_t kClientIdLenAt = 16;

template <class Msg>
std::vector<std::uint8_t> encoded(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return b;
}

void put_be(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * (n - 1 - i)));
}

exc::teleop_cmd_t teleop() {
  exc::teleop_cmd_t m{};
  m.seq = 1'000'000'018;
  m.client_id = "cab";
  m.mode = exc::teleop_cmd_t::MODE_JOINT;
  m.axes[0] = 0.5;
  m.deadman = true;
  return m;
}

exc::task_cmd_t task(std::vector<double> p) {
  exc::task_cmd_t m{};
  m.seq = 7;
  m.client_id = "station";
  m.kind = exc::task_cmd_t::KIND_DIG;
  m.num_params = static_cast<std::int16_t>(p.size());
  m.params = std::move(p);
  return m;
}

// task_cmd_t: after client_id ("station" + NUL = 8 bytes): session, daemon time, kind.
constexpr std::size_t kNumParamsAt = kClientIdLenAt + 4 + 8 + 8 + 8 + 1;

TEST(WireCheck, WellFormedCommandsPassAndDecode) {
  const auto t = encoded(teleop());
  EXPECT_EQ(teleop_wire_error(t), nullptr);
  exc::teleop_cmd_t td;
  ASSERT_TRUE(decode_message(t, td));
  EXPECT_EQ(td.client_id, "cab");
  for (const auto& p : {std::vector<double>{}, std::vector<double>{5.0, -1.0, 0.3}}) {
    const auto k = encoded(task(p));
    EXPECT_EQ(task_wire_error(k), nullptr);
    exc::task_cmd_t kd;
    ASSERT_TRUE(decode_message(k, kd));
    EXPECT_EQ(kd.params, p);
  }
}

// The fuzzer's finding (test/fuzz/corpus/lcm_commands/ubsan_client_id_len_int32_min).
TEST(WireCheck, ClientIdLengthInt32MinIsRefusedNamingTheField) {
  auto b = encoded(teleop());
  put_be(b, kClientIdLenAt, 0x80000000u, 4);
  const char* why = teleop_wire_error(b);
  ASSERT_NE(why, nullptr);
  EXPECT_STREQ(why, "teleop_cmd_t.client_id: string length outside 1..bytes left");
  exc::teleop_cmd_t m;
  EXPECT_FALSE(decode_message(b, m));
}

TEST(WireCheck, EveryBadStringLengthIsRefusedForBothTypes) {
  // 0 (no room for the NUL: assign(SIZE_MAX)), negative, and longer than the message.
  for (const std::uint32_t len : {0u, 0xffffffffu, 0x80000000u, 0x7fffffffu, 1000u}) {
    auto t = encoded(teleop());
    put_be(t, kClientIdLenAt, len, 4);
    EXPECT_STREQ(teleop_wire_error(t), "teleop_cmd_t.client_id: string length outside 1..bytes left") << len;
    auto k = encoded(task({1.0}));
    put_be(k, kClientIdLenAt, len, 4);
    EXPECT_STREQ(task_wire_error(k), "task_cmd_t.client_id: string length outside 1..bytes left") << len;
    exc::task_cmd_t m;
    EXPECT_FALSE(decode_message(k, m)) << len;
  }
}

TEST(WireCheck, NegativeOrOversizedParamCountIsRefused) {
  for (const std::uint16_t n :
       {std::uint16_t{0xffff}, std::uint16_t{0x8000}, std::uint16_t{0x7fff}, std::uint16_t{5}}) {
    auto k = encoded(task({1.0, 2.0, 3.0}));  // room for 3 doubles + auth + mac: 5 would read the mac
    put_be(k, kNumParamsAt, n, 2);
    const char* why = task_wire_error(k);
    ASSERT_NE(why, nullptr) << n;
    if (n == 5) {
      EXPECT_STREQ(why, "task_cmd_t: truncated after params");
    } else {
      EXPECT_STREQ(why, "task_cmd_t.num_params: array length outside 0..bytes left / 8") << n;
    }
    exc::task_cmd_t m;
    EXPECT_FALSE(decode_message(k, m)) << n;
  }
}

TEST(WireCheck, EveryTruncationAndATrailingByteIsRefused) {
  const auto t = encoded(teleop());
  const auto k = encoded(task({1.0, 2.0}));
  for (std::size_t n = 0; n < t.size(); ++n)
    EXPECT_NE(teleop_wire_error(std::span(t.data(), n)), nullptr) << n;
  for (std::size_t n = 0; n < k.size(); ++n) EXPECT_NE(task_wire_error(std::span(k.data(), n)), nullptr) << n;
  auto t1 = t;
  t1.push_back(0);
  EXPECT_STREQ(teleop_wire_error(t1), "teleop_cmd_t: bytes after the last field");
  auto k1 = k;
  k1.push_back(0);
  EXPECT_STREQ(task_wire_error(k1), "task_cmd_t: bytes after the last field");
}

// Through the daemon's receiver: counted as malformed, nothing reaches the loop.
TEST(WireCheck, TheReceiverCountsItMalformedAndDeliversNothing) {
  const Key key = Key::generate();
  InMemoryTransport bus;
  CommandReceiver rx(bus, key, ReceiverConfig{}, [] { return std::int64_t{5'000'000'000}; });
  rx.note_daemon_time(7'000'000);
  exc::teleop_cmd_t m = teleop();
  m.session_id = rx.session_id();
  m.daemon_time_ns = 7'000'000;
  sign(key, kTeleopChannel, m);
  auto b = encoded(m);
  put_be(b, kClientIdLenAt, 0x80000000u, 4);
  ASSERT_TRUE(bus.publish(kTeleopChannel, b));
  auto k = encoded(
      testing::signed_task(key, {rx.session_id(), 7'000'000}, "station", 1, exc::task_cmd_t::KIND_ENABLE));
  put_be(k, kNumParamsAt, 0xffff, 2);
  ASSERT_TRUE(bus.publish(kTaskChannel, k));
  rx.poll(0);
  TeleopCommand tc;
  TaskCommand kc;
  EXPECT_FALSE(rx.try_read(tc));
  EXPECT_FALSE(rx.try_read(kc));
  EXPECT_EQ(rx.counts().gate.of(DropReason::kMalformed), 2u);
  EXPECT_EQ(rx.counts().gate.accepted_teleop + rx.counts().gate.accepted_task, 0u);
}

}  // namespace
}  // namespace exc::lcm
