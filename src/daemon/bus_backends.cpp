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
#include "exc/sim_truth_t.hpp"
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

// The fields exc-sim --lcm publishes, the same way (sim/exc_sim_main.cpp). (liblcm's codecs pun
// doubles as int64_t: exc_lcm's users build with -fno-strict-aliasing, src/lcm/CMakeLists.txt.)
exc::sim_truth_t to_message(const sim::Truth& t, std::int64_t seq) {
  exc::sim_truth_t m{};  // a field added to the .lcm later is sent as 0, not as stack garbage
  m.time_ns = t.time_ns;
  m.seq = seq;
  for (int j = 0; j < 3; ++j) {
    m.theta[j] = t.theta_rad[static_cast<std::size_t>(j)];
    m.omega[j] = t.omega_rad_s[static_cast<std::size_t>(j)];
  }
  m.stick_end_x = t.stick_end_m[0];
  m.stick_end_z = t.stick_end_m[1];
  m.tip_x = t.tip_m[0];
  m.tip_z = t.tip_m[1];
  m.bucket_angle = t.bucket_angle_rad;
  m.soil_height_at_tip = t.soil_surface_z_m;
  m.tip_depth = t.tip_depth_m;
  m.cut_force_x = t.soil_force_n[0];
  m.cut_force_z = t.soil_force_n[1];
  m.bucket_load_kg = t.bucket_load_kg;
  m.bucket_fill_m3 = t.bucket_fill_m3;
  m.bucket_fill_fraction = t.bucket_fill_fraction;
  m.soil_profile_x0 = t.soil_profile_x0_m;
  m.soil_profile_dx = t.soil_profile_dx_m;
  for (int k = 0; k < sim::kSoilProfileSamples; ++k)
    m.soil_profile_z[k] = t.soil_profile_z_m[static_cast<std::size_t>(k)];
  return m;
}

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
        (void)lcm::publish_message(transport_, lcm::kSimTruthChannel, to_message(t, ++seq));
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
