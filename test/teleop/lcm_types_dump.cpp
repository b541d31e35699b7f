// Test helper for teleop.lcm_java_jar: writes one encoded exc.arm_state_t (tip_x = 6.4,
// fault_text "jar check") to FILE and prints every type's fingerprint as lcm-gen's C++ sees it,
// "exc.TYPE HASH" per line, for the Java side (LcmJarCheck.java) to compare against.
#include <cstdio>
#include <vector>

#include "exc/arm_state_t.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/guidance_t.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc/teleop_cmd_t.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  exc::arm_state_t m{};
  m.tip_x = 6.4;
  m.fault_text = "jar check";
  std::vector<unsigned char> buf(static_cast<std::size_t>(m.getEncodedSize()));
  if (m.encode(buf.data(), 0, static_cast<int>(buf.size())) < 0) return 1;
  std::FILE* f = std::fopen(argv[1], "wb");
  if (!f || std::fwrite(buf.data(), 1, buf.size(), f) != buf.size()) return 1;
  std::fclose(f);
  std::printf("exc.arm_state_t %lld\n", static_cast<long long>(exc::arm_state_t::getHash()));
  std::printf("exc.teleop_cmd_t %lld\n", static_cast<long long>(exc::teleop_cmd_t::getHash()));
  std::printf("exc.task_cmd_t %lld\n", static_cast<long long>(exc::task_cmd_t::getHash()));
  std::printf("exc.task_status_t %lld\n", static_cast<long long>(exc::task_status_t::getHash()));
  std::printf("exc.sim_truth_t %lld\n", static_cast<long long>(exc::sim_truth_t::getHash()));
  std::printf("exc.command_reply_t %lld\n", static_cast<long long>(exc::command_reply_t::getHash()));
  std::printf("exc.guidance_t %lld\n", static_cast<long long>(exc::guidance_t::getHash()));
  return 0;
}
