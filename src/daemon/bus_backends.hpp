// The daemon's composition root for CAN buses: registers every backend this build has with
// exc_can's bus registry before the first open_bus(). exc_can's own backends are always there;
// the simulator only when configured with -DEXC_WITH_SIM=ON (bus_backends.cpp is the one file of
// the daemon that knows exc_sim exists).
#pragma once

#include <memory>

namespace exc::can {
class CanBus;
}
namespace exc::lcm {
class Transport;
}

namespace exc::daemon {

/// Idempotent; start-up only (allocates).
void register_bus_backends();

/// Publishes a simulated bus's ground truth (EXC_SIM_TRUTH, 100 Hz of simulated time, what
/// `exc-sim --lcm` sends) while it lives. Returns nullptr when `bus` is not the simulator.
///
/// Threading: the simulator calls its truth hook from inside the control loop's bus calls, so
/// the hook only copies the snapshot into a wait-free triple buffer (no allocation, lock or I/O
/// in the loop); a helper thread of its own (SCHED_OTHER, started here) encodes and publishes the
/// newest snapshot every 5 ms, skipping older ones if it falls behind. Destroy it before the bus
/// and the transport (the destructor detaches the hook and joins the thread).
class SimTruthPublisher {
 public:
  virtual ~SimTruthPublisher() = default;
};
[[nodiscard]] std::unique_ptr<SimTruthPublisher> publish_sim_truth(can::CanBus& bus,
                                                                   lcm::Transport& transport);

}  // namespace exc::daemon
