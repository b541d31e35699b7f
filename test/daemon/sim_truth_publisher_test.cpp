// excavatord --bus sim publishes the simulator's ground truth on EXC_SIM_TRUTH (what
// exc-calibrate-arm collect --sim-truth measures with), off the loop's thread: the truth hook the
// loop's bus calls only fills a buffer, a helper thread publishes. A bus that is not the
// simulator publishes nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "bus_backends.hpp"
#include "exc/can/bus_registry.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/sim/sim_bus.hpp"
#include "exc/sim_truth_t.hpp"

namespace exc::daemon {
namespace {

TEST(SimTruthPublisher, TheEmbeddedSimulatorPublishesItsTruthAt100Hz) {
  sim::SimBus bus(std::string(EXC_SOURCE_DIR) + "/sim/plants/ze205e.yaml", 1);
  lcm::InMemoryTransport transport;
  std::unique_ptr<SimTruthPublisher> pub = publish_sim_truth(bus, transport);
  ASSERT_NE(pub, nullptr);
  // One simulated second, in 10 ms steps as the loop advances it, with the helper thread running.
  for (int i = 0; i < 100; ++i) {
    bus.advance(10'000'000);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const sim::Truth now = bus.truth();
  pub.reset();  // joins the thread: nothing is published after this
  // Read as a station reads it: the subscription decodes, the handler (another function: see
  // bus_backends.cpp on liblcm's aliasing) keeps the newest.
  int n = 0;
  exc::sim_truth_t last{};
  const auto counters = lcm::subscribe_message<exc::sim_truth_t>(transport, lcm::kSimTruthChannel,
                                                                 [&](const exc::sim_truth_t& m) {
                                                                   last = m;
                                                                   ++n;
                                                                 });
  while (transport.handle(0) > 0) {
  }
  EXPECT_EQ(counters->decode_failures.load(), 0u);
  // Newest-value handoff: a slow publisher skips, never lags (this host runs the plant in the
  // test's thread at a few times real time: a tenth of the 100 is plenty).
  EXPECT_GE(n, 10);
  EXPECT_LE(n, 101);
  EXPECT_NEAR(static_cast<double>(last.time_ns) * 1e-9, static_cast<double>(now.time_ns) * 1e-9, 0.011);
  EXPECT_NEAR(last.tip_x, now.tip_m[0], 1e-3);
  EXPECT_NEAR(last.tip_z, now.tip_m[1], 1e-3);
  EXPECT_EQ(last.seq, n);
}

TEST(SimTruthPublisher, ABusThatIsNotTheSimulatorHasNoTruth) {
  register_bus_backends();
  const std::uint32_t ids[] = {0x18F00000};
  std::unique_ptr<can::CanBus> bus = can::open_bus("cannelloni:127.0.0.1:29000:29001", ids, {});
  lcm::InMemoryTransport transport;
  EXPECT_EQ(publish_sim_truth(*bus, transport), nullptr);
}

}  // namespace
}  // namespace exc::daemon
