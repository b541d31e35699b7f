#include "bus_backends.hpp"

#if EXC_WITH_SIM
#include <atomic>
#include <chrono>
#include <thread>

#include "exc/can/can_bus.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/realtime_buffer.hpp"
#include "exc/lcm/transport.hpp"
#include "exc/sim/sim_bus.hpp"
#include "exc/sim/truth_message.hpp"
#endif

namespace exc::daemon {

void register_bus_backends() {
  // An explicit call rather than a self-registering static in exc_sim: exc_sim is a static
  // library, and an object file nobody references is never linked in, so such a static would
  // silently not run.
#if EXC_WITH_SIM
  sim::register_sim_bus();
#endif
}

#if EXC_WITH_SIM
namespace {

class SimTruthThread final : public SimTruthPublisher {
 public:
  SimTruthThread(sim::SimBus& bus, lcm::Transport& transport) : bus_(bus), transport_(transport) {
    // Called in the loop's thread: a copy into the triple buffer, nothing else.
    bus_.set_truth_callback([this](const sim::Truth& t) { (void)latest_.write(t); });
    thread_ = std::thread([this] { run(); });
  }
  ~SimTruthThread() override {
    bus_.set_truth_callback({});
    stop_.store(true);
    thread_.join();
  }
  SimTruthThread(const SimTruthThread&) = delete;
  SimTruthThread& operator=(const SimTruthThread&) = delete;

 private:
  void run() {
    sim::Truth t{};
    std::int64_t seq = 0;
    while (!stop_.load()) {
      if (latest_.try_read(t)) {
        (void)lcm::publish_message(transport_, lcm::kSimTruthChannel, sim::to_sim_truth_message(t, ++seq));
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  }

  sim::SimBus& bus_;
  lcm::Transport& transport_;
  lcm::LatestValue<sim::Truth> latest_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

std::unique_ptr<SimTruthPublisher> publish_sim_truth(can::CanBus& bus, lcm::Transport& transport) {
  auto* sim = dynamic_cast<sim::SimBus*>(&bus);
  if (sim == nullptr) return nullptr;
  return std::make_unique<SimTruthThread>(*sim, transport);
}
#else
std::unique_ptr<SimTruthPublisher> publish_sim_truth(can::CanBus& /*bus*/, lcm::Transport& /*transport*/) {
  return nullptr;
}
#endif

}  // namespace exc::daemon
