// Test helper for udpm_netns_test.sh: a CommandReceiver on an LCM URL, standing in for the
// daemon's command side. Runs for --duration seconds, then prints its counters as
// "name value" lines and exits 0. With --state N it also publishes N EXC_STATE snapshots at
// 100 Hz through a StatePublisher, with the session id and daemon time commands must echo (so
// exc-teleop can command it at all), and answers every task command it reads as accepted.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/state_publisher.hpp"

int main(int argc, char** argv) {
  std::string url, key_file;
  double duration_s = 3;
  int states = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--lcm")
      url = argv[i + 1];
    else if (a == "--key")
      key_file = argv[i + 1];
    else if (a == "--duration")
      duration_s = std::atof(argv[i + 1]);
    else if (a == "--state")
      states = std::atoi(argv[i + 1]);
    else {
      std::cerr << "lcm_probe: unknown option " << a << "\n";
      return 2;
    }
  }
  std::string error;
  auto key = exc::lcm::load_key_file(key_file, error);
  if (!key) {
    std::cerr << "lcm_probe: " << error << "\n";
    return 2;
  }
  exc::lcm::LcmTransport lcm(url);
  exc::lcm::CommandReceiver rx(lcm, *key);
  exc::lcm::StatePublisher pub(lcm);
  rx.start();
  pub.start();
  std::cout << "ready" << std::endl;
  std::uint64_t teleop_read = 0, tasks_read = 0, deadman_samples = 0;
  const auto t0 = std::chrono::steady_clock::now();
  exc::lcm::ArmStateSnapshot s;
  for (int cycle = 0; std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(duration_s);
       ++cycle) {
    exc::lcm::TeleopCommand t;
    exc::lcm::TaskCommand k;
    if (rx.try_read(t)) {
      ++teleop_read;
      if (t.deadman) ++deadman_samples;
      s.theta[0] = t.axes[0];
    }
    while (rx.try_read(k)) {
      // As the daemon's loop does: every task command read is answered (EXC_REPLY).
      ++tasks_read;
      exc::lcm::CommandVerdict v;
      v.client = k.client;
      v.seq = k.seq;
      v.kind = k.kind;
      v.result = exc::lcm::ReplyResult::kAccepted;
      v.set_reason("probe: read");
      rx.post_verdict(v);
    }
    if (cycle < states) {
      // As the daemon's LcmIo does: the session id goes out in EXC_STATE, and the daemon time is
      // noted before it is published (commands echo it; command_gate.hpp).
      s.seq = cycle;
      s.time_ns = exc::lcm::monotonic_now_ns();
      s.session_id = rx.session_id();
      s.mode = exc::arm_state_t::MODE_JOINT_TELEOP;
      rx.note_daemon_time(s.time_ns);
      pub.try_publish(s);
    }
    std::this_thread::sleep_until(t0 + std::chrono::milliseconds(10 * (cycle + 1)));
  }
  pub.stop();
  rx.stop();
  const auto c = rx.counts();
  std::cout << "accepted_teleop " << c.gate.accepted_teleop << "\n"
            << "accepted_task " << c.gate.accepted_task << "\n"
            << "teleop_read " << teleop_read << "\n"
            << "deadman_samples " << deadman_samples << "\n"
            << "tasks_read " << tasks_read << "\n"
            << "state_published " << pub.counts().state_published << "\n"
            << "receive_buffer_drops " << c.receive_buffer_drops << "\n";
  for (std::size_t i = 0; i < exc::lcm::kDropReasonCount; ++i) {
    std::cout << "dropped_" << exc::lcm::to_string(static_cast<exc::lcm::DropReason>(i)) << " "
              << c.gate.dropped[i] << "\n";
  }
  return 0;
}
