// Test helper for the browser test of exc-view: records every EXC_STATE as the daemon published
// it, independently of exc-view, so the test can judge the page against the daemon's own figures.
// One CSV row per message, flushed (read live):
//   wall_ms (CLOCK_REALTIME at receipt [ms], the clock the page's Date.now() reads),time_ns,seq,
//   tip_x,tip_z,mode,fault_code
// usage: view_probe --lcm URL --out CSV --duration S       prints "ready" once subscribed
#include <time.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "exc/arm_state_t.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"  // monotonic_now_ns
#include "exc/lcm/transport.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}
double wall_ms() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}
}  // namespace

int main(int argc, char** argv) {
  std::string url, out;
  double duration_s = 60;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--lcm")
      url = argv[i + 1];
    else if (a == "--out")
      out = argv[i + 1];
    else if (a == "--duration")
      duration_s = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "view_probe: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (url.empty() || !f) {
    std::fprintf(stderr, "view_probe: needs --lcm URL and a writable --out CSV\n");
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::fprintf(f, "wall_ms,time_ns,seq,tip_x,tip_z,mode,fault_code\n");
  exc::lcm::LcmTransport lcm(exc::lcm::with_receive_buffer(url));
  exc::lcm::subscribe_message<exc::arm_state_t>(lcm, exc::lcm::kStateChannel, [&](const exc::arm_state_t& m) {
    std::fprintf(f, "%.3f,%lld,%lld,%.6f,%.6f,%d,%d\n", wall_ms(), static_cast<long long>(m.time_ns),
                 static_cast<long long>(m.seq), m.tip_x, m.tip_z, m.mode, m.fault_code);
    std::fflush(f);
  });
  std::printf("ready\n");
  std::fflush(stdout);
  const std::int64_t end = exc::lcm::monotonic_now_ns() + static_cast<std::int64_t>(duration_s * 1e9);
  while (!g_stop && exc::lcm::monotonic_now_ns() < end) lcm.handle(100);
  std::fclose(f);
  return 0;
}
