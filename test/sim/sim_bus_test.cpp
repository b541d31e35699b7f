#include "exc/sim/sim_bus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "exc/can/j1939.hpp"
#include "exc/core/arm_model.hpp"
#include "sim_test_util.hpp"

// Heap allocations counted while armed, to prove the lock-step hot path allocates nothing.
#include "../support/malloc_counter.hpp"

namespace exc::sim {
namespace {

using exc::can::CanFrame;
using exc::can::IoStatus;
using exc::can::PlcState;
using test::kDeg;
constexpr std::int64_t kMs = 1'000'000;

// A minimal daemon: one command frame per 10 ms cycle, then advance.
struct MiniDaemon {
  SimBus& bus;
  std::uint8_t counter = 0;
  std::array<CanFrame, 64> rx{};
  void cycle(std::array<std::int16_t, 3> duty, bool enable, bool send = true) {
    (void)bus.drain(rx);
    if (send) {
      exc::can::PlcCommand c;
      c.duty = duty;
      c.enable = enable;
      c.counter = counter;
      counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
      (void)bus.send(exc::can::encode_plc_command(c));
    }
    bus.advance(10 * kMs);
  }
  void enable() {
    cycle({0, 0, 0}, false);
    cycle({0, 0, 0}, true);
  }
};

// Latest arm-plane angle phi_i of every sensor from frames (per the plant's axis/sign mapping).
struct SensorView {
  std::array<double, kSensors> phi{};
  std::array<int, kSensors> count{};
  void take(const PlantConfig& c, const CanFrame& f) {
    exc::can::SlopeReading r;
    if (exc::can::decode_ssi2(f, r) != exc::can::DecodeStatus::kOk) return;
    for (int i = 0; i < kSensors; ++i)
      if (c.sensors[i].address == r.source) {
        const double v = c.sensors[i].axis == SensorAxis::kPitch ? r.pitch_rad : r.roll_rad;
        phi[i] = c.sensors[i].sign * v;
        ++count[i];
      }
  }
};

TEST(SimBus, SensorFramesSatisfyEquation1WithTheTrueParameters) {
  SimBus bus(test::no_load(), 42);
  const PlantConfig& c = bus.plant().config();
  const exc::core::ArmParameters p = bus.true_arm_parameters();
  for (const auto& pose : {std::array<double, 3>{0.3, 1.8, 1.0}, std::array<double, 3>{-0.4, 1.0, 0.2}}) {
    bus.set_pose(pose);
    std::array<CanFrame, 64> buf{};
    exc::core::JointVector mean = exc::core::JointVector::Zero();
    int n = 0;
    for (int cyc = 0; cyc < 100; ++cyc) {
      bus.advance(10 * kMs);
      SensorView v;
      const std::size_t k = bus.drain(buf);
      for (std::size_t i = 0; i < k; ++i) v.take(c, buf[i]);
      if (cyc < 20) continue;  // let the filters and pressures settle
      const exc::core::SensorAngles phi(v.phi[0], v.phi[1], v.phi[2], v.phi[3]);
      mean += exc::core::joint_angles_from_sensors(p, phi);
      ++n;
    }
    mean /= n;
    const Truth t = bus.truth();
    for (int j = 0; j < kJoints; ++j) EXPECT_NEAR(mean[j], t.theta_rad[j], 0.01 * kDeg) << "joint " << j;
    // The machine file's nominal lengths put the stick end centimetres off: calibration matters.
    exc::core::ArmParameters nominal = p;
    nominal.l1_m = 5.7;
    nominal.l2_m = 2.925;
    const exc::core::JointVector tv(t.theta_rad[0], t.theta_rad[1], t.theta_rad[2]);
    const Eigen::Vector2d believed = exc::core::stick_end_position(nominal, tv);
    const Eigen::Vector2d real = exc::core::stick_end_position(p, tv);
    EXPECT_GT(std::hypot(believed.x() - real.x(), believed.y() - real.y()), 0.02);
  }
}

TEST(SimBus, FramesArriveInOrderAtTheirRates) {
  SimBus bus(test::no_load(), 1);
  std::array<CanFrame, 256> buf{};
  std::array<int, 256> by_source{};
  std::int64_t last = 0;
  for (int cyc = 0; cyc < 100; ++cyc) {  // 1 s
    bus.advance(10 * kMs);
    const std::size_t n = bus.drain(buf);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_LE(buf[i].timestamp_ns, bus.now_ns());
      EXPECT_GE(buf[i].timestamp_ns, last);
      last = buf[i].timestamp_ns;
      ++by_source[exc::can::parse_id(buf[i].id).source];
    }
  }
  for (int a : {0xE2, 0xE3, 0xE4, 0xE5}) EXPECT_NEAR(by_source[a], 100, 1) << a;
  EXPECT_NEAR(by_source[exc::can::kPlcAddress], 50, 1);
  CanFrame f;
  EXPECT_EQ(bus.receive(f, 5 * kMs), IoStatus::kTimeout);  // time never moves in receive()
}

TEST(SimBus, DeterministicForASeed) {
  auto record = [](std::uint64_t seed) {
    SimBus bus(test::no_load(), seed);
    MiniDaemon d{bus};
    d.enable();
    std::vector<std::uint8_t> bytes;
    for (int cyc = 0; cyc < 100; ++cyc) {
      d.cycle({600, -500, 400}, true);
      CanFrame f;
      while (bus.receive(f, 0) == IoStatus::kOk) bytes.insert(bytes.end(), f.data.begin(), f.data.end());
    }
    return std::make_pair(bytes, bus.truth().theta_rad);
  };
  const auto a = record(5), b = record(5), c = record(6);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);  // the noise differs with the seed
}

TEST(SimBus, CommandsMoveTheArmAndTheWatchdogStopsIt) {
  SimBus bus(test::no_load(), 3);
  MiniDaemon d{bus};
  d.enable();
  EXPECT_EQ(bus.plc().state(), PlcState::kEnabled);
  const double before = bus.truth().theta_rad[kBoom];
  for (int i = 0; i < 100; ++i) d.cycle({800, 0, 0}, true);
  EXPECT_GT(bus.truth().theta_rad[kBoom], before + 5 * kDeg);  // positive duty raises the boom
  // The daemon stops sending: 40 ms later still enabled, 50 ms later neutral.
  const std::int64_t last = bus.plc().last_valid_ns();
  bus.advance(last + 49 * kMs - bus.now_ns());
  EXPECT_EQ(bus.plc().state(), PlcState::kEnabled);
  bus.advance(1 * kMs);
  EXPECT_EQ(bus.plc().state(), PlcState::kWatchdogTripped);
  EXPECT_EQ(bus.truth().duty[kBoom], 0.0);
  bus.advance(1500 * kMs);  // the spool closes with its lag; the arm rings out on the oil
  EXPECT_NEAR(bus.truth().spool[kBoom], 0.0, 1e-3);
  EXPECT_NEAR(bus.truth().omega_rad_s[kBoom], 0.0, 0.02);
  // The status frame reports the trip.
  CanFrame f;
  exc::can::PlcStatus s;
  bool seen = false;
  while (bus.receive(f, 0) == IoStatus::kOk)
    if (exc::can::decode_plc_status(f, s) == exc::can::DecodeStatus::kOk)
      seen = s.state == PlcState::kWatchdogTripped;
  EXPECT_TRUE(seen);
}

TEST(SimBus, DroppedCommandFramesTripTheWatchdog) {
  SimBus bus(test::no_load(), 3);
  MiniDaemon d{bus};
  d.enable();
  bus.set_drop_probability(FrameDirection::kToPlc, 1.0);
  for (int i = 0; i < 6; ++i) d.cycle({300, 0, 0}, true);
  EXPECT_EQ(bus.plc().state(), PlcState::kWatchdogTripped);
}

TEST(SimBus, CorruptedCommandsAreRejectedByCrc) {
  SimBus bus(test::no_load(), 3);
  bus.set_corrupt_probability(FrameDirection::kToPlc, 1.0);
  MiniDaemon d{bus};
  d.enable();
  for (int i = 0; i < 10; ++i) d.cycle({300, 0, 0}, true);
  EXPECT_NE(bus.plc().state(), PlcState::kEnabled);
  EXPECT_GE(bus.plc().counters().bad_frame, 10u);
}

TEST(SimBus, BusOffSilencesEverything) {
  SimBus bus(test::no_load(), 3);
  bus.advance(100 * kMs);
  bus.set_bus_off(true);
  EXPECT_EQ(bus.state(), exc::can::BusState::kBusOff);
  EXPECT_EQ(bus.send(CanFrame{}), IoStatus::kError);
  bus.advance(100 * kMs);
  CanFrame f;
  EXPECT_EQ(bus.receive(f, 0), IoStatus::kTimeout);
  bus.set_bus_off(false);
  bus.advance(20 * kMs);
  EXPECT_EQ(bus.receive(f, 0), IoStatus::kOk);
}

TEST(SimBus, SensorFaultsReachTheBus) {
  SimBus bus(test::no_load(), 3);
  const PlantConfig& c = bus.plant().config();
  std::array<CanFrame, 256> buf{};
  bus.set_sensor_fault(kStickSensor, SensorFault::kStopped);
  bus.add_sensor_jump(kBoomSensor, 10 * kDeg);
  bus.advance(200 * kMs);
  SensorView v;
  const std::size_t n = bus.drain(buf);
  for (std::size_t i = 0; i < n; ++i) v.take(c, buf[i]);
  EXPECT_EQ(v.count[kStickSensor], 0);
  EXPECT_GT(v.count[kBoomSensor], 15);
  const double true_phi1 = bus.truth().theta_rad[0] + c.sensors[kBoomSensor].alpha_rad;
  EXPECT_NEAR(v.phi[kBoomSensor], true_phi1 + 10 * kDeg, 0.2 * kDeg);
}

TEST(SimBus, EStopAndLeverFlags) {
  SimBus bus(test::no_load(), 3);
  MiniDaemon d{bus};
  d.enable();
  bus.set_operator_lever(true);
  bus.set_plc_estop(true);
  d.cycle({500, 0, 0}, true);
  EXPECT_EQ(bus.plc().state(), PlcState::kEStop);
  bus.advance(40 * kMs);
  CanFrame f;
  exc::can::PlcStatus s;
  while (bus.receive(f, 0) == IoStatus::kOk) (void)exc::can::decode_plc_status(f, s);
  EXPECT_TRUE(s.estop_input);
  EXPECT_TRUE(s.operator_lever);
}

TEST(SimBus, HotPathDoesNotAllocate) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  SimBus bus(test::no_load(), 9);
  MiniDaemon d{bus};
  d.enable();
  d.cycle({500, 500, 500}, true);
  g_allocations = 0;
  g_armed = true;
  for (int i = 0; i < 200; ++i) d.cycle({500, -500, 500}, true);
  (void)bus.truth();
  g_armed = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(SimBus, NaiveProportionalCommandDoesNotTrackExactly) {
  // A naive open-loop map duty = omega_d / omega_max (no dead-zone compensation, no model of
  // omega(theta)) must leave a clear error: the plant is not the idealisation.
  SimBus bus(test::no_load(), 4);
  MiniDaemon d{bus};
  d.enable();
  const double omega_d = -0.15, omega_max = 0.5;
  const auto duty = static_cast<std::int16_t>(1000.0 * omega_d / omega_max);
  double err = 0.0;
  int n = 0;
  for (int i = 0; i < 300; ++i) {
    d.cycle({0, duty, 0}, true);
    if (i > 50) err += std::abs(bus.truth().omega_rad_s[kStick] - omega_d), ++n;
  }
  EXPECT_GT(err / n, 0.03);
}

TEST(SimBus, LockStepSpeed) {
  SimBus bus(test::no_load(), 2);
  MiniDaemon d{bus};
  d.enable();
  const std::int64_t start_ns = bus.now_ns();
  double boom_min = bus.truth().theta_rad[0];
  double boom_max = boom_min;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2000; ++i) {
    d.cycle({static_cast<std::int16_t>(i % 400 < 200 ? 700 : -700), 400, -300}, true);
    boom_min = std::min(boom_min, bus.truth().theta_rad[0]);
    boom_max = std::max(boom_max, bus.truth().theta_rad[0]);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("lock-step: 20 s simulated in %.3f s wall = %.0fx real time\n", wall, 20.0 / wall);
  // What the closed-loop tests rely on: lock-step advances exactly the simulated time asked for,
  // really simulates it (the boom, driven up and down, moves), and runs faster than real time
  // (about 190x here, exc-bench sim_speed; a sanitizer build keeps a wide margin).
  EXPECT_EQ(bus.now_ns() - start_ns, 2000 * 10 * kMs);
  EXPECT_GT(boom_max - boom_min, 0.05) << "the boom did not move: nothing was simulated";
  EXPECT_LT(wall, 20.0) << "lock-step ran slower than real time";
}

}  // namespace
}  // namespace exc::sim
