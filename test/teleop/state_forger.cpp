// Test helper for answers_netns_test.sh: an attacker on the LCM network. Publishes forged
// EXC_STATE at 100 Hz (unsigned, as every EXC_STATE is): --session N (0: copy the real daemon's,
// heard on EXC_STATE) and a daemon time --ahead-s seconds beyond the newest real one heard.
// usage: state_forger --lcm URL [--session N] [--ahead-s S] [--duration S]
// Prints "ready" once it has heard the daemon; exits 0 after --duration seconds.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "exc/arm_state_t.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/transport.hpp"

int main(int argc, char** argv) {
  std::string url;
  long long session = 0;
  double ahead_s = 86400, duration_s = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--lcm") {
      url = argv[i + 1];
    } else if (a == "--session") {
      session = std::atoll(argv[i + 1]);
    } else if (a == "--ahead-s") {
      ahead_s = std::atof(argv[i + 1]);
    } else if (a == "--duration") {
      duration_s = std::atof(argv[i + 1]);
    } else {
      std::fprintf(stderr, "state_forger: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  exc::lcm::LcmTransport lcm(url);
  std::int64_t real_session = 0, real_time = 0;
  exc::lcm::subscribe_message<exc::arm_state_t>(lcm, exc::lcm::kStateChannel, [&](const exc::arm_state_t& m) {
    if (m.seq >= 0) {  // ours carry seq -1
      real_session = m.session_id;
      real_time = std::max(real_time, m.time_ns);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  while (real_session == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) lcm.handle(50);
  if (real_session == 0) {
    std::fprintf(stderr, "state_forger: no EXC_STATE heard\n");
    return 1;
  }
  std::printf("ready\n");
  std::fflush(stdout);
  exc::arm_state_t f{};
  f.seq = -1;  // marks ours for the subscription above
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(duration_s)) {
    lcm.handle(0);
    f.session_id = session != 0 ? session : real_session;
    f.time_ns = real_time + static_cast<std::int64_t>(ahead_s * 1e9);
    exc::lcm::publish_message(lcm, exc::lcm::kStateChannel, f);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return 0;
}
