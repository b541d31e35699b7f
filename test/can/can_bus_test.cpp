// CanBus defaults (drain), bus-state logic and the open_bus() URL factory.
#include "exc/can/can_bus.hpp"

#include <linux/can/error.h>

#include <gtest/gtest.h>

#include <array>
#include <deque>

namespace exc::can {
namespace {

/// A minimal backend: frames queued by the test, to check the CanBus defaults.
class QueueBus : public CanBus {
 public:
  std::deque<CanFrame> q;
  int receive_calls = 0;
  IoStatus send(const CanFrame&) noexcept override { return IoStatus::kOk; }
  IoStatus receive(CanFrame& f, std::int64_t timeout_ns) noexcept override {
    ++receive_calls;
    EXPECT_EQ(timeout_ns, 0);  // drain never waits
    if (q.empty()) return IoStatus::kTimeout;
    f = q.front();
    q.pop_front();
    return IoStatus::kOk;
  }
  [[nodiscard]] BusStats stats() const noexcept override { return {}; }
  [[nodiscard]] BusState state() const noexcept override { return BusState::kActive; }
};

TEST(CanBusDrain, TakesEverythingQueuedUpToTheSpan) {
  QueueBus bus;
  for (std::uint32_t i = 0; i < 5; ++i) bus.q.push_back(CanFrame{.id = i});
  std::array<CanFrame, 3> out;
  ASSERT_EQ(bus.drain(out), 3u);
  EXPECT_EQ(out[2].id, 2u);
  EXPECT_EQ(bus.receive_calls, 3);  // stops at the span's end without an extra receive
  ASSERT_EQ(bus.drain(out), 2u);
  EXPECT_EQ(out[0].id, 3u);
  EXPECT_EQ(bus.drain(out), 0u);
  EXPECT_EQ(bus.drain(std::span<CanFrame>{}), 0u);
}

CanFrame err(std::uint32_t cls, std::uint8_t crtl = 0) {
  CanFrame f;
  f.error = true;
  f.id = cls;
  f.len = 8;
  f.data[1] = crtl;
  return f;
}

TEST(BusState, FollowsControllerErrorFrames) {
  EXPECT_EQ(next_bus_state(BusState::kActive, err(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)),
            BusState::kWarning);
  EXPECT_EQ(next_bus_state(BusState::kWarning, err(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE)),
            BusState::kPassive);
  EXPECT_EQ(next_bus_state(BusState::kPassive, err(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE)), BusState::kActive);
  EXPECT_EQ(next_bus_state(BusState::kPassive, err(CAN_ERR_BUSOFF | CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE)),
            BusState::kBusOff);
  EXPECT_EQ(next_bus_state(BusState::kBusOff, err(CAN_ERR_RESTARTED)), BusState::kActive);
  EXPECT_EQ(next_bus_state(BusState::kBusOff, err(CAN_ERR_ACK)), BusState::kBusOff);
  CanFrame data;
  data.id = CAN_ERR_BUSOFF;  // a data frame whose id happens to look like a class
  EXPECT_EQ(next_bus_state(BusState::kActive, data), BusState::kActive);
  EXPECT_STREQ(to_string(BusState::kBusOff), "bus off");
  EXPECT_STREQ(to_string(IoStatus::kWouldBlock), "would block");
}

TEST(OpenBus, RejectsUnknownSchemesNamingTheUrl) {
  for (const char* url : {"", "vcan0", "can:can0", "sim", "sim:plant.yaml", "cannelloni:", "replay:"}) {
    try {
      (void)open_bus(url);
      FAIL() << url;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(url), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace exc::can
