// LcmMachineLink against a real daemon in-process over memq://: the daemon's own pieces (the
// CommandReceiver with its gate, the StatePublisher, LcmIo, the ControlLoop on the simulated
// plant, run by the LoopRunner) on one LCM transport, and the calibration tool's link on the same
// transport. The daemon runs in lock-step with the link (StepLink: each advance() is one control
// cycle on the plant's clock, then the link waits for that cycle's EXC_STATE), not paced by the
// wall clock: a loaded test machine must not make the loop "overrun" (the real-time pacer and its
// overrun fault are loop_runner_test's and safety_latency's), and the test sees the same cycles
// on every run. The link engages like an operator station (signed enable, centred
// sticks), drives a joint through EXC_TELEOP, sees EXC_STATE, EXC_TASK_STATUS and EXC_SIM_TRUTH,
// and its stop leaves the machine neutral and disabled; with the wrong key nothing is accepted.
#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <filesystem>

#include "control_loop.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/lcm_link.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/state_publisher.hpp"
#include "exc/rig/plant_source.hpp"
#include "exc/sim/sim_bus.hpp"
#include "exc/sim_truth_t.hpp"
#include "lcm_io.hpp"
#include "loop_runner.hpp"

namespace exc::calib {
namespace {

/// excavatord's LCM side and loop, in-process, on `transport`, one control cycle per step().
class InProcessDaemon {
 public:
  InProcessDaemon(lcm::Transport& transport, const lcm::Key& key)
      : machine_(core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml")),
        bus_(rig::without_soil(
                 rig::load_plant_source(std::string(EXC_SOURCE_DIR) + "/sim/plants/ze205e.yaml")),
             5),
        // The gate's clock is the plant's, as the loop's: lock-step time throughout.
        receiver_(transport, lcm::KeyRing::shared(key), receiver_config(machine_),
                  [this] { return bus_.now_ns(); }),
        publisher_(transport),
        io_(receiver_, publisher_),
        loop_(machine_, bus_, io_, io_),
        runner_(loop_, daemon::control_period_ns(machine_), bus_, daemon::Pacing::kLockstep),
        transport_(transport) {
    // EXC_SIM_TRUTH as exc-sim publishes it (from the loop's thread: a test, allocation is fine).
    bus_.set_truth_callback([this](const sim::Truth& t) {
      exc::sim_truth_t m{};
      m.time_ns = t.time_ns;
      m.seq = ++truth_seq_;
      for (std::size_t j = 0; j < 3; ++j) {
        m.theta[j] = t.theta_rad[j];
        m.omega[j] = t.omega_rad_s[j];
      }
      m.stick_end_x = t.stick_end_m[0];
      m.stick_end_z = t.stick_end_m[1];
      m.tip_x = t.tip_m[0];
      m.tip_z = t.tip_m[1];
      (void)lcm::publish_message(transport_, lcm::kSimTruthChannel, m);
    });
    loop_.send_neutral();
    publisher_.start();  // EXC_STATE leaves through the daemon's own publisher thread
  }
  ~InProcessDaemon() { publisher_.stop(); }
  /// One control cycle: every command on the transport through the gate (the receiver's thread
  /// would have done it by now), then the loop's cycle and the rest of the period on the plant.
  void step() {
    while (receiver_.poll(0) > 0) {
    }
    runner_.step();
  }
  /// The simulated time [s].
  [[nodiscard]] double time_s() const { return static_cast<double>(bus_.now_ns()) * 1e-9; }
  [[nodiscard]] sim::Truth truth() const { return bus_.truth(); }

 private:
  static lcm::ReceiverConfig receiver_config(const core::MachineConfig& m) {
    lcm::ReceiverConfig c;
    c.gate.max_age_ns = static_cast<std::int64_t>(m.safety.teleop_timeout_s * 1e9);
    return c;
  }
  core::MachineConfig machine_;
  sim::SimBus bus_;
  lcm::CommandReceiver receiver_;
  lcm::StatePublisher publisher_;
  daemon::LcmIo io_;
  daemon::ControlLoop loop_;
  daemon::LoopRunner runner_;
  lcm::Transport& transport_;
  std::int64_t truth_seq_ = 0;
};

/// The LcmMachineLink the tool uses, with the in-process daemon stepped once per advance():
/// advance() is one control cycle, and returns once that cycle's EXC_STATE has arrived (the
/// publisher thread sends it; a state is dated at the start of its cycle).
class StepLink final : public MachineLink {
 public:
  StepLink(LcmMachineLink& link, InProcessDaemon& daemon) : link_(link), daemon_(daemon) {}
  bool advance() override {
    const double cycle_start_s = daemon_.time_s();
    daemon_.step();
    received_.clear();
    // Several states may come in one link advance, an older one first; wait for this cycle's.
    while (link_.advance()) {
      received_.insert(received_.end(), link_.received().begin(), link_.received().end());
      if (time_s(*link_.state()) >= cycle_start_s - 1e-9) break;
    }
    state_ = link_.state();
    status_ = link_.task_status();
    truth_ = link_.truth();
    return !received_.empty();
  }
  bool send_teleop(const std::array<double, 3>& axes, bool deadman) override {
    return link_.send_teleop(axes, deadman);
  }
  std::int64_t send_task(int kind, std::span<const double> params = {}) override {
    return link_.send_task(kind, params);
  }
  [[nodiscard]] std::string describe() const override { return link_.describe() + " (lock-step)"; }

 private:
  LcmMachineLink& link_;
  InProcessDaemon& daemon_;
};

LcmLinkOptions shared_transport() {
  LcmLinkOptions o;
  o.client_id = "calib-test";
  o.pump = true;  // the test's one thread pumps the shared memq:// transport (no receiver thread)
  return o;
}

TEST(LcmMachineLink, EngagesDrivesAJointSeesStateStatusAndTruthAndStopsTheMachine) {
  lcm::LcmTransport transport("memq://");
  const lcm::Key key = lcm::Key::generate();
  LcmMachineLink lcm_link(transport, key, shared_transport());  // subscribed before anyone pumps
  InProcessDaemon daemon(transport, key);
  StepLink link(lcm_link, daemon);
  std::string why;
  ASSERT_TRUE(engage_joint_teleop(link, why)) << why;
  ASSERT_TRUE(link.state());
  EXPECT_TRUE(link.state()->enabled);
  EXPECT_EQ(link.state()->mode, kModeJointTeleop);
  ASSERT_TRUE(link.task_status());
  EXPECT_EQ(link.task_status()->control_client, "calib-test");
  EXPECT_EQ(link.task_status()->state, kStateSucceeded);
  ASSERT_TRUE(link.truth());  // EXC_SIM_TRUTH

  // Drive the bucket 0.25 rad up by the tool's position loop; judged by the plant's truth.
  const std::array<double, 3> start = link.state()->theta;
  std::array<double, 3> target = start;
  target[2] += 0.25;
  DriveOptions d;
  d.timeout_s = 20.0;
  ASSERT_EQ(
      drive_to(link, core::load_machine_config(std::string(EXC_SOURCE_DIR) + "/config/machines/ze205e.yaml"),
               target, d, nullptr),
      "");
  EXPECT_NEAR(link.truth()->theta_rad[2] - start[2], 0.25,
              0.08);  // the nominal file's alpha3 is off by 3 deg
  EXPECT_NEAR(link.state()->theta[2], target[2], 0.03);
  // Several messages per advance are possible, never none.
  EXPECT_FALSE(link.received().empty());

  stop_machine(link);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(link.advance());
  EXPECT_FALSE(link.state()->enabled);
  for (double duty : link.state()->duty) EXPECT_EQ(duty, 0.0);
}

TEST(LcmMachineLink, WithAnotherKeyTheDaemonAcceptsNothingAndEngageSaysSo) {
  lcm::LcmTransport transport("memq://");
  LcmMachineLink lcm_link(transport, lcm::Key::generate(), shared_transport());
  InProcessDaemon daemon(transport, lcm::Key::generate());
  StepLink link(lcm_link, daemon);
  std::string why;
  EXPECT_FALSE(engage_joint_teleop(link, why, 1.0));
  EXPECT_NE(why.find("did not engage joint teleop"), std::string::npos) << why;
  ASSERT_TRUE(link.state());
  EXPECT_FALSE(link.state()->enabled);
}

TEST(LcmMachineLink, WithoutADaemonAdvanceTimesOutAndNothingIsSent) {
  lcm::LcmTransport transport("memq://");
  LcmLinkOptions o;
  o.timeout_ms = 100;
  LcmMachineLink link(transport, lcm::Key::generate(), o);
  EXPECT_FALSE(link.advance());
  EXPECT_FALSE(link.send_teleop({0, 0, 0}, true));  // no session to sign for
  EXPECT_EQ(link.send_task(kTaskEnable), 0);
  std::string why;
  EXPECT_FALSE(engage_joint_teleop(link, why));
  EXPECT_NE(why.find("no EXC_STATE"), std::string::npos) << why;
}

// The collect CLIs' one set-up (open_lcm_link): each failing step is named with its option and
// value; a good one gives a working link and installs the Ctrl-C handlers.
TEST(OpenLcmLink, NamesTheOptionThatFailedAndInstallsTheStopHandlers) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "exc_open_lcm_link_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string key_file = (dir / "station.key").string();
  std::string error;
  ASSERT_TRUE(lcm::write_key_file(key_file, lcm::Key::generate(), error)) << error;
  auto what = [](auto&& f) {
    try {
      f();
    } catch (const LinkSetupError& e) {
      return std::string(e.what());
    }
    return std::string("(no LinkSetupError)");
  };
  const std::string missing = (dir / "missing.key").string();
  EXPECT_EQ(what([&] { (void)open_lcm_link(missing, "memq://", "op1"); }).rfind("--key " + missing + ": ", 0),
            0u);
  EXPECT_EQ(what([&] { (void)open_lcm_link(key_file, "bogus://x", "op1"); }).rfind("--lcm bogus://x: ", 0),
            0u);
  EXPECT_EQ(what([&] {
              (void)open_lcm_link(key_file, "memq://", "two words");
            }).rfind("--client-id two words: ", 0),
            0u);

  LcmSession s = open_lcm_link(key_file, "memq://", "op1");
  ASSERT_TRUE(s.transport && s.link);
  EXPECT_EQ(s.link->describe().find("memq://") != std::string::npos, true) << s.link->describe();
  EXPECT_FALSE(stop_requested().load());
  std::raise(SIGINT);  // the handler, not the default action (which would end this test)
  EXPECT_TRUE(stop_requested().load());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exc::calib
