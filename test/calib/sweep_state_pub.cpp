// exc_sweep_state_pub: the daemon's loop on the simulated excavator (lock-step, the closed-loop
// harness) runs two calibration sweep tasks on the stick (up, then down) and publishes every
// EXC_STATE it would publish over the given LCM URL, so that lcm-logger can record a real log of
// them (test/calib/sweep_log_udpm_test.sh). It writes the rows sweep_data_from_states makes of
// what it published; `--check LOG ROWS.csv` reads an lcm-logger file with read_state_log and
// compares its rows with those, byte for byte.
//
//   exc_sweep_state_pub publish URL ROWS.csv
//   exc_sweep_state_pub check LOG ROWS.csv
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "exc/calib/joint_data.hpp"
#include "harness.hpp"
#include "state_sample_of.hpp"

namespace {

namespace lcm = exc::lcm;
namespace calib = exc::calib;
namespace daemon = exc::daemon;

using calib::testing::sample_of;

int publish(const std::string& url, const std::string& rows_file) {
  ::lcm::LCM lc(url);
  if (!lc.good()) {
    std::cerr << "cannot open LCM at " << url << "\n";
    return 1;
  }
  daemon::testing::Harness h;
  std::vector<calib::StateSample> published;
  std::vector<std::uint8_t> buf;
  auto step = [&](int n) {
    for (int i = 0; i < n; ++i) {
      h.run(1);
      exc::arm_state_t msg;
      lcm::to_lcm(h.sink.last_state, msg);
      if (lc.publish("EXC_STATE", &msg) != 0) std::cerr << "publish failed\n";
      published.push_back(sample_of(h.sink.last_state, static_cast<int>(published.size()) + 1));
      // Paced so that the logger on the same loopback keeps up (lock-step runs ~50x real time).
      std::this_thread::sleep_for(std::chrono::microseconds(300));
    }
  };
  step(30);
  h.commands.teleop({0, 0, 0}, true);
  h.commands.task(lcm::TaskKind::kEnable);
  step(10);
  const int j = 1;
  for (const double duty : {0.6, -0.6}) {
    const double margin = h.loop.modes().sweep().margin_rad(j, duty);
    const double th = h.loop.estimate().theta[j];
    const double stop = duty > 0 ? std::min(th + 0.8, h.machine.limits.joints.upper[j] - margin - 0.01)
                                 : std::max(th - 0.8, h.machine.limits.joints.lower[j] + margin + 0.01);
    h.commands.task(lcm::TaskKind::kCalibrationSweep, {static_cast<double>(j), duty, stop});
    step(2);
    int n = 0;
    while (h.loop.sweep_running() && n++ < 3000) step(1);
    if (h.sink.last_status.state != exc::task_status_t::STATE_SUCCEEDED) {
      std::cerr << "sweep did not succeed: " << h.sink.last_status.message.data() << "\n";
      return 1;
    }
    step(50);  // at rest between the runs
  }
  const calib::SweepData d = calib::sweep_data_from_states(published, "published", "");
  std::ofstream(rows_file) << calib::to_csv(d);
  std::size_t swept = 0;
  for (const calib::SweepSample& s : d.samples) swept += s.duty[j] != 0.0 ? 1 : 0;
  std::printf("published %zu EXC_STATE, %zu sweep rows\n", published.size(), swept);
  return 0;
}

int check(const std::string& log, const std::string& rows_file) {
  try {
    const calib::SweepData d = calib::load_sweep_log(log);
    std::ifstream in(rows_file);
    const std::string expected((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string got = calib::to_csv(d);
    std::printf("read %zu rows from %s\n", d.samples.size(), log.c_str());
    if (got != expected) {
      std::cerr << "the log's rows differ from the published ones (" << got.size() << " vs "
                << expected.size() << " bytes)\n";
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "publish") return publish(argv[2], argv[3]);
  if (argc == 4 && std::string(argv[1]) == "check") return check(argv[2], argv[3]);
  std::cerr << "usage: exc_sweep_state_pub publish URL ROWS.csv | check LOG ROWS.csv\n";
  return 2;
}
