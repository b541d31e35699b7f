// Test helper for the exc-teleop process tests (tmux keyboard, joystick FIFO): a stand-in for
// excavatord's LCM side that records what an operator's station sends. It publishes EXC_STATE at
// 100 Hz (a session id, its own CLOCK_MONOTONIC as daemon time, a fixed arm pose, an optional
// fault text) and EXC_TASK_STATUS at 5 Hz and after every task command: an enable gives control
// to its client, a disable takes it back, a pause / resume is answered RUNNING as the daemon does
// with a dig running ("pausing: ..." / "resumed"), every other kind REJECTED with a reason. Every EXC_TELEOP
// / EXC_TASK message is written to the CSV --out as it arrives, with whether its MAC verifies with --key and
// whether it names this session:
//   t_s (CLOCK_REALTIME [s]),channel,client,seq,mode,a1,a2,a3,lock,deadman,kind,num_params,mac_ok,session_ok
// With --passive it publishes nothing (a real daemon is on the bus) and also writes every
// EXC_SIM_TRUTH to --truth-out CSV (t_s,tip_x,tip_z,omega1..3,theta1..3), on the same clock as
// the commands, so a test can tell how long the plant took to stop after the deadman went, and
// with --state-out every EXC_STATE's duties and estimated angles (t_s,duty1..3,theta1..3): when
// the daemon went neutral, and where it thinks the arm is. Both are flushed per row (read live).
// usage: teleop_recorder --lcm URL --key FILE --out CSV [--duration S] [--fault TEXT]
//                        [--passive --truth-out CSV [--state-out CSV]]
// Prints "ready" once subscribed; exits 0 after --duration seconds or on SIGTERM / SIGINT.
#include <time.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "exc/arm_state_t.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"  // monotonic_now_ns
#include "exc/lcm/transport.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc/teleop_cmd_t.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}
}  // namespace

int main(int argc, char** argv) {
  std::string url, key_file, out_file, fault, truth_file, state_file;
  bool passive = false;
  double duration_s = 30;
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--passive") {
      passive = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "teleop_recorder: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--lcm")
      url = argv[i + 1];
    else if (a == "--key")
      key_file = argv[i + 1];
    else if (a == "--out")
      out_file = argv[i + 1];
    else if (a == "--duration")
      duration_s = std::atof(argv[i + 1]);
    else if (a == "--truth-out")
      truth_file = argv[i + 1];
    else if (a == "--state-out")
      state_file = argv[i + 1];
    else if (a == "--fault")
      fault = argv[i + 1];
    else {
      std::fprintf(stderr, "teleop_recorder: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::string error;
  const auto key = exc::lcm::load_key_file(key_file, error);
  if (!key || out_file.empty()) {
    std::fprintf(stderr, "teleop_recorder: %s\n", key ? "--out CSV is required" : error.c_str());
    return 2;
  }
  std::FILE* out = std::fopen(out_file.c_str(), "w");
  if (!out) return 2;
  std::fprintf(out, "t_s,channel,client,seq,mode,a1,a2,a3,lock,deadman,kind,num_params,mac_ok,session_ok\n");
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  exc::lcm::LcmTransport lcm(url);
  const std::int64_t session = static_cast<std::int64_t>(std::random_device{}() | 1u) << 20;
  const std::int64_t t0 = exc::lcm::monotonic_now_ns();
  // CSV times are CLOCK_REALTIME seconds (bash's $EPOCHREALTIME), so a test script can tell when
  // a command arrived relative to the keys it sent without starting a process per time stamp.
  const auto t_s = [] {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  };
  const auto run_s = [&] { return static_cast<double>(exc::lcm::monotonic_now_ns() - t0) * 1e-9; };

  exc::task_status_t status{};
  status.state = exc::task_status_t::STATE_IDLE;
  bool status_due = true;
  exc::lcm::subscribe_message<exc::teleop_cmd_t>(
      lcm, exc::lcm::kTeleopChannel, [&](const exc::teleop_cmd_t& m) {
        std::fprintf(out, "%.6f,EXC_TELEOP,%s,%lld,%d,%.4f,%.4f,%.4f,%d,%d,0,0,%d,%d\n", t_s(),
                     m.client_id.c_str(), static_cast<long long>(m.seq), m.mode, m.axes[0], m.axes[1],
                     m.axes[2], m.bucket_lock ? 1 : 0, m.deadman ? 1 : 0,
                     exc::lcm::verify(*key, exc::lcm::kTeleopChannel, m) ? 1 : 0,
                     m.session_id == session ? 1 : 0);
        std::fflush(out);
      });
  exc::lcm::subscribe_message<exc::task_cmd_t>(lcm, exc::lcm::kTaskChannel, [&](const exc::task_cmd_t& m) {
    const bool ok = exc::lcm::verify(*key, exc::lcm::kTaskChannel, m) && m.session_id == session;
    std::fprintf(out, "%.6f,EXC_TASK,%s,%lld,0,0,0,0,0,0,%d,%d,%d,%d\n", t_s(), m.client_id.c_str(),
                 static_cast<long long>(m.seq), m.kind, m.num_params,
                 exc::lcm::verify(*key, exc::lcm::kTaskChannel, m) ? 1 : 0, m.session_id == session ? 1 : 0);
    std::fflush(out);
    if (!ok || passive) return;
    status.task_seq = m.seq;
    status.kind = m.kind;
    status.progress = 0;
    if (m.kind == exc::task_cmd_t::KIND_ENABLE) {
      status.control_client = m.client_id;
      status.enabled = true;
      status.state = exc::task_status_t::STATE_SUCCEEDED;
      status.message = "";
    } else if (m.kind == exc::task_cmd_t::KIND_DISABLE) {
      status.control_client = "";
      status.enabled = false;
      status.state = exc::task_status_t::STATE_SUCCEEDED;
      status.message = "";
    } else if (m.kind == exc::task_cmd_t::KIND_PAUSE || m.kind == exc::task_cmd_t::KIND_RESUME) {
      // As the daemon answers them with a dig running (control_loop.cpp).
      status.state = exc::task_status_t::STATE_RUNNING;
      status.message =
          m.kind == exc::task_cmd_t::KIND_PAUSE ? "pausing: decelerating on the path" : "resumed";
    } else {
      status.state = exc::task_status_t::STATE_REJECTED;
      status.message = "recorder: no controller for this task";
    }
    status_due = true;
  });
  std::FILE* truth = truth_file.empty() ? nullptr : std::fopen(truth_file.c_str(), "w");
  if (truth) {
    std::fprintf(truth, "t_s,tip_x,tip_z,omega1,omega2,omega3,theta1,theta2,theta3\n");
    exc::lcm::subscribe_message<exc::sim_truth_t>(
        lcm, exc::lcm::kSimTruthChannel, [&](const exc::sim_truth_t& m) {
          std::fprintf(truth, "%.6f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f\n", t_s(), m.tip_x, m.tip_z,
                       m.omega[0], m.omega[1], m.omega[2], m.theta[0], m.theta[1], m.theta[2]);
          std::fflush(truth);
        });
  }
  // --passive with a daemon: EXC_STATE's duties (t_s,duty1,duty2,duty3) on the same clock, so a
  // test can tell the daemon's neutral from the plant coming to rest.
  std::FILE* state = passive && !state_file.empty() ? std::fopen(state_file.c_str(), "w") : nullptr;
  if (state) {
    std::fprintf(state, "t_s,duty1,duty2,duty3,theta1,theta2,theta3\n");
    exc::lcm::subscribe_message<exc::arm_state_t>(
        lcm, exc::lcm::kStateChannel, [&](const exc::arm_state_t& m) {
          std::fprintf(state, "%.6f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f\n", t_s(), m.duty[0], m.duty[1], m.duty[2],
                       m.theta[0], m.theta[1], m.theta[2]);
          std::fflush(state);
        });
  }
  std::printf("ready\n");
  std::fflush(stdout);

  exc::arm_state_t st{};
  st.session_id = session;
  st.theta[0] = 0.6;
  st.theta[1] = 1.9;
  st.theta[2] = 0.9;
  st.stick_end_x = 5.79;
  st.stick_end_z = 1.71;
  st.tip_x = 6.4;
  st.tip_z = 0.4;
  st.bucket_angle = 1.54;
  st.mode = exc::arm_state_t::MODE_JOINT_TELEOP;
  st.fault_code = fault.empty() ? 0 : 42;
  st.fault_text = fault;
  st.receive_buffer_drops = -1;
  std::int64_t next_state = exc::lcm::monotonic_now_ns(), next_status = next_state;
  for (std::int64_t seq = 1; !g_stop && run_s() < duration_s;) {
    const std::int64_t now = exc::lcm::monotonic_now_ns();
    if (passive) {
      lcm.handle(5);
      continue;
    }
    if (now >= next_state) {
      st.time_ns = now;
      st.seq = seq++;
      st.enabled = status.enabled;
      exc::lcm::publish_message(lcm, exc::lcm::kStateChannel, st);
      next_state += 10'000'000;
    }
    if (status_due || now >= next_status) {
      status.time_ns = now;
      ++status.seq;
      exc::lcm::publish_message(lcm, exc::lcm::kTaskStatusChannel, status);
      status_due = false;
      next_status = now + 200'000'000;
    }
    lcm.handle(2);
  }
  std::fclose(out);
  if (truth) std::fclose(truth);
  if (state) std::fclose(state);
  return 0;
}
