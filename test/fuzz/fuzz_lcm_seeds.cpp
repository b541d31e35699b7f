// Writes the seed records of fuzz_lcm_commands (record format at the top of that file) into a
// folder: real signed commands as exc-teleop sends them (session id, echoed daemon time, seq from
// the daemon time, MAC with the fuzzer's test keys), in the sessions the fuzzer runs.
//   usage: fuzz_lcm_seeds DIR      (the committed corpus is test/fuzz/corpus/lcm_commands)
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "exc/lcm/auth.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/messages.hpp"
#include "fuzz_lcm_keys.hpp"

namespace {

using namespace exc;

struct Records {
  std::vector<std::uint8_t> bytes;
  explicit Records(bool per_client) { bytes.push_back(per_client ? 1 : 0); }
  template <class Msg>
  void add(std::uint8_t op, const Msg& msg) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(b.data(), 0, static_cast<int>(b.size()));
    bytes.push_back(op);
    bytes.push_back(static_cast<std::uint8_t>(b.size() & 0xff));
    bytes.push_back(static_cast<std::uint8_t>(b.size() >> 8));
    bytes.insert(bytes.end(), b.begin(), b.end());
  }
};

std::int64_t g_seq = fuzz::kStartNs / 1000;

exc::teleop_cmd_t teleop(const lcm::Key* key, const char* client, double boom, bool deadman,
                         std::int64_t session = fuzz::kSession) {
  exc::teleop_cmd_t m{};
  m.seq = ++g_seq;
  m.client_id = client;
  m.session_id = session;
  m.daemon_time_ns = fuzz::kStartNs;
  m.mode = exc::teleop_cmd_t::MODE_JOINT;
  m.axes[0] = boom;
  m.deadman = deadman;
  m.auth = exc::teleop_cmd_t::AUTH_NONE;
  if (key != nullptr) lcm::sign(*key, lcm::kTeleopChannel, m);
  return m;
}

exc::task_cmd_t task(const lcm::Key& key, const char* client, std::int8_t kind,
                     std::vector<double> params = {}, std::int64_t session = fuzz::kSession) {
  exc::task_cmd_t m{};
  m.seq = ++g_seq;
  m.client_id = client;
  m.session_id = session;
  m.daemon_time_ns = fuzz::kStartNs;
  m.kind = kind;
  m.params = std::move(params);
  m.num_params = static_cast<std::int16_t>(m.params.size());
  lcm::sign(key, lcm::kTaskChannel, m);
  return m;
}

bool write(const std::string& path, const Records& r) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(r.bytes.data()), static_cast<std::streamsize>(r.bytes.size()));
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_lcm_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const lcm::Key shared = fuzz::test_key(0x01), op1 = fuzz::test_key(0x41), op2 = fuzz::test_key(0x81);
  constexpr std::uint8_t kTeleop = 0, kTask = 1, kStamp = 2, kTen = 0x10;
  using T = exc::task_cmd_t;

  // A session with the shared key: enable, centred sticks, boom up, the same sample again, dig,
  // cancel, disable.
  Records s(false);
  s.add(kTask, task(shared, "cab", T::KIND_ENABLE));
  s.add(kTeleop | kTen, teleop(&shared, "cab", 0.0, true));
  const auto up = teleop(&shared, "cab", 0.5, true);
  s.add(kTeleop | kTen, up);
  s.add(kTeleop, up);
  s.add(kTask, task(shared, "cab", T::KIND_DIG, {6.0, -1.0, 0.5}));
  s.add(kTask, task(shared, "cab", T::KIND_CANCEL));
  s.add(kTask | kTen, task(shared, "cab", T::KIND_DISABLE));
  bool ok = write(dir + "/shared_session", s);

  // Per-station keys: op1 takes control, op2 is refused, op2's stop is let through.
  Records p(true);
  p.add(kTask, task(op1, "op1", T::KIND_ENABLE));
  p.add(kTeleop | kTen, teleop(&op1, "op1", 0.0, true));
  p.add(kTask, task(op2, "op2", T::KIND_ENABLE));
  p.add(kTeleop | kTen, teleop(&op2, "op2", 0.3, true));
  p.add(kTask, task(op2, "op2", T::KIND_DISABLE));
  p.add(kTask, task(op1, "op1", T::KIND_TRAJECTORY, {0.0, 0.3, 1.7, 1.2, 2.0, 0.4, 1.6, 1.1}));
  p.add(kTeleop | kTen, teleop(&op1, "op1", -0.2, true));
  ok = write(dir + "/per_station", p) && ok;

  // A recording of another daemon session: dropped as it is, accepted once stamped (re-signed).
  Records r(false);
  r.add(kTask, task(shared, "cab", T::KIND_ENABLE, {}, 0x1234));
  r.add(kTask | kStamp, task(shared, "cab", T::KIND_ENABLE, {}, 0x1234));
  r.add(kTeleop | kStamp | kTen, teleop(&shared, "cab", 0.0, true, 0x1234));
  r.add(kTeleop | kStamp, teleop(&shared, "cab", 0.8, true, 0x1234));
  ok = write(dir + "/other_session", r) && ok;

  // Unsigned and tampered commands.
  Records u(false);
  u.add(kTeleop, teleop(nullptr, "cab", 1.0, true));
  auto tampered = teleop(&shared, "cab", 0.1, true);
  tampered.axes[0] = 1.0;
  u.add(kTeleop, tampered);
  ok = write(dir + "/unsigned_tampered", u) && ok;

  // Signed, this session, but echoing absurd daemon times (a client with an uninitialised or
  // wrapped clock): the oldest and the newest an int64 can say. Both are stale.
  Records t(false);
  auto ancient = teleop(nullptr, "cab", 0.2, true);
  ancient.daemon_time_ns = INT64_MIN;
  lcm::sign(shared, lcm::kTeleopChannel, ancient);
  t.add(kTeleop, ancient);
  auto future = teleop(nullptr, "cab", 0.2, true);
  future.daemon_time_ns = INT64_MAX;
  lcm::sign(shared, lcm::kTeleopChannel, future);
  t.add(kTeleop, future);
  ok = write(dir + "/absurd_daemon_times", t) && ok;

  // Pause and resume (KIND_PAUSE / KIND_RESUME): the holder digs, pauses, resumes; a second client
  // pauses (a stop, let through) and tries to resume (refused: not the controller); a pause with a
  // parameter (malformed).
  Records pr(false);
  pr.add(kTask, task(shared, "cab", T::KIND_ENABLE));
  pr.add(kTeleop | kTen, teleop(&shared, "cab", 0.0, true));
  pr.add(kTask, task(shared, "cab", T::KIND_DIG, {6.0, -1.0, 0.5}));
  pr.add(kTask | kTen, task(shared, "cab", T::KIND_PAUSE));
  pr.add(kTask | kTen, task(shared, "cab", T::KIND_RESUME));
  pr.add(kTask, task(shared, "spotter", T::KIND_PAUSE));
  pr.add(kTask, task(shared, "spotter", T::KIND_RESUME));
  pr.add(kTask, task(shared, "cab", T::KIND_PAUSE, {1.0}));
  pr.add(kTask | kTen, task(shared, "cab", T::KIND_DISABLE));
  ok = write(dir + "/pause_resume", pr) && ok;
  return ok ? 0 : 1;
}
