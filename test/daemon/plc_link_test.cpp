#include "plc_link.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace exc::daemon {
namespace {

TEST(PlcLink, CommandFramesCarryDutyCounterAndEnable) {
  PlcLink link{core::PlcConfig{}};
  const can::CanFrame f1 = link.command_frame({0.5, -0.25, std::nan("")}, true);
  can::PlcCommand c;
  ASSERT_EQ(can::decode_plc_command(f1, c), can::DecodeStatus::kOk);
  EXPECT_EQ(c.duty[0], 500);
  EXPECT_EQ(c.duty[1], -250);
  EXPECT_EQ(c.duty[2], 0);  // NaN is neutral
  EXPECT_TRUE(c.enable);
  const can::CanFrame f2 = link.command_frame({2.0, -3.0, 0}, false);
  can::PlcCommand c2;
  ASSERT_EQ(can::decode_plc_command(f2, c2), can::DecodeStatus::kOk);
  EXPECT_EQ(c2.duty[0], 1000);
  EXPECT_EQ(c2.duty[1], -1000);
  EXPECT_EQ((c.counter + 1) & 0x0F, c2.counter);
}

TEST(PlcLink, StatusFramesAreCheckedForCrcAndCounter) {
  PlcLink link{core::PlcConfig{}};
  can::PlcStatus s;
  s.state = can::PlcState::kEnabled;
  s.key_on = true;
  s.counter = 7;
  can::CanFrame f = can::encode_plc_status(s);
  f.timestamp_ns = 123;
  EXPECT_TRUE(link.handle(f));
  ASSERT_TRUE(link.have_status());
  EXPECT_EQ(link.status().state, can::PlcState::kEnabled);
  EXPECT_EQ(link.status_time_ns(), 123);
  // The same frame again: a repeated counter is not fresh.
  f.timestamp_ns = 456;
  EXPECT_TRUE(link.handle(f));
  EXPECT_EQ(link.counts().stale_counter, 1u);
  EXPECT_EQ(link.status_time_ns(), 123);
  // A corrupted one.
  s.counter = 8;
  can::CanFrame g = can::encode_plc_status(s);
  g.data[0] ^= 0x01;
  EXPECT_TRUE(link.handle(g));
  EXPECT_EQ(link.counts().bad_crc, 1u);
  // Someone else's frame is not ours.
  can::CanFrame other = g;
  other.id = 0x18FEF100;
  EXPECT_FALSE(link.handle(other));
}

}  // namespace
}  // namespace exc::daemon
