// libFuzzer target: the LCM command path as the daemon runs it — bytes on EXC_TELEOP / EXC_TASK
// through an InMemoryTransport into a CommandReceiver (decode -> CommandGate -> mailboxes), with
// fixed test keys and a fixed session id so that the fuzzer also reaches the accepted path.
//
// Input: byte 0 picks the key ring (bit 0: per-client keys for "op1" and "op2", else one shared
// key), then records: op (1 byte), length (2 bytes little-endian, at most 1024), the bytes.
// op bit 0: EXC_TASK (else EXC_TELEOP); bit 1: "stamp" — if the bytes decode as the channel's
// type, give them this daemon's session id, an echoed daemon time 0..255 ms old and a seq near the
// daemon time, and sign them (as a client that heard EXC_STATE would); bit 2: sign the bytes as
// they are (auth byte and MAC, the last 33 bytes); bit 3: deliver on the other channel; bits 4-5:
// time passes first (0, 10 ms, 150 ms, 6 s); bit 6: sign with the wrong key.
//
// Invariants, per delivered message: it is counted exactly once (accepted, or dropped for one
// reason); nothing reaches the loop's mailbox unless accepted. An accepted command: re-verifies
// with its client's key over the bytes exactly as delivered; names this daemon's session; echoes a
// daemon time not ahead of the published one and at most the teleop timeout behind; has a seq
// above every earlier accepted seq of that client on that channel and within the gate's lead of
// the daemon time (unless every earlier one is stale, the gate's eviction rule); has well-formed fields
// (finite axes in [-1, 1], a printable client id); and the same bytes delivered again are dropped as
// replayed.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "exc/lcm/auth.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/messages.hpp"
#include "exc/lcm/transport.hpp"
#include "fuzz_lcm_keys.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace exc;
using fuzz::check;

using fuzz::kMaxAgeNs;
using fuzz::kSession;
using fuzz::kStartNs;
const lcm::Key kShared = fuzz::test_key(0x01);
const lcm::Key kOp1 = fuzz::test_key(0x41);
const lcm::Key kOp2 = fuzz::test_key(0x81);

std::uint64_t events(const lcm::GateCounts& c) {
  return c.accepted_teleop + c.accepted_task + c.dropped_total();
}

/// The last 33 bytes are `int8_t auth` and `byte mac[32]` in both command types.
void sign_raw(const lcm::Key& key, std::string_view channel, std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 1 + lcm::kMacBytes) return;
  const std::size_t mac_at = bytes.size() - lcm::kMacBytes;
  bytes[mac_at - 1] = 1;  // AUTH_HMAC_SHA512_256
  std::memset(bytes.data() + mac_at, 0, lcm::kMacBytes);
  std::vector<std::uint8_t> input;
  lcm::mac_input(channel, bytes, input);
  const auto mac = lcm::compute_mac(key, input);
  std::memcpy(bytes.data() + mac_at, mac.data(), lcm::kMacBytes);
}

/// Independent re-check of an accepted command's MAC over the bytes as delivered.
bool reverifies(const lcm::Key& key, std::string_view channel, const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 1 + lcm::kMacBytes || bytes[bytes.size() - lcm::kMacBytes - 1] != 1) return false;
  std::vector<std::uint8_t> zeroed = bytes;
  std::memset(zeroed.data() + zeroed.size() - lcm::kMacBytes, 0, lcm::kMacBytes);
  std::vector<std::uint8_t> input;
  lcm::mac_input(channel, zeroed, input);
  return lcm::compute_mac(key, input) == [&] {
    std::array<std::uint8_t, lcm::kMacBytes> m{};
    std::memcpy(m.data(), bytes.data() + bytes.size() - lcm::kMacBytes, m.size());
    return m;
  }();
}

template <class Msg>
std::vector<std::uint8_t> encode(const Msg& msg) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(msg.getEncodedSize()));
  check(msg.encode(out.data(), 0, static_cast<int>(out.size())) == static_cast<int>(out.size()));
  return out;
}

/// "Stamps" bytes that decode as Msg: session, fresh echoed time, seq near the daemon time.
template <class Msg>
bool stamp(std::vector<std::uint8_t>& bytes, std::int64_t daemon_now_ns, const lcm::Key& key,
           std::string_view channel) {
  Msg msg;
  if (!lcm::decode_message(bytes, msg)) return false;
  msg.session_id = kSession;
  msg.daemon_time_ns = daemon_now_ns - static_cast<std::int64_t>(msg.daemon_time_ns & 0xff) * 1'000'000;
  msg.seq = daemon_now_ns / 1000 + (msg.seq % 4096);
  if (!lcm::sign(key, channel, msg)) return false;
  bytes = encode(msg);
  return true;
}

struct Fields {
  bool decoded = false;
  std::string client;
  std::int64_t seq = 0;
  std::int64_t session = 0;
  std::int64_t daemon_time_ns = 0;
};

template <class Msg>
Fields fields_of(const std::vector<std::uint8_t>& bytes) {
  Fields f;
  Msg msg;
  if (!lcm::decode_message(bytes, msg)) return f;
  f.decoded = true;
  f.client = msg.client_id;
  f.seq = msg.seq;
  f.session = msg.session_id;
  f.daemon_time_ns = msg.daemon_time_ns;
  return f;
}

bool printable_id(std::string_view id) {
  if (id.empty() || id.size() > lcm::kClientIdMax) return false;
  for (const char c : id) {
    if (c < 0x21 || c > 0x7e) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, std::size_t size) {
  if (size < 1) return 0;
  check(lcm::sodium_ready());
  const bool per_client = (data[0] & 1) != 0;
  lcm::KeyRing ring;
  if (per_client) {
    ring.add("op1", kOp1);
    ring.add("op2", kOp2);
  } else {
    ring = lcm::KeyRing::shared(kShared);
  }
  const auto key_for = [&](const std::string& client, bool wrong) -> const lcm::Key& {
    if (!per_client) return wrong ? kOp1 : kShared;
    const bool two = client == "op2";
    return (two != wrong) ? kOp2 : kOp1;
  };

  std::int64_t now_ns = kStartNs;
  lcm::InMemoryTransport transport;
  lcm::ReceiverConfig config;
  config.gate.session_id = kSession;
  config.gate.max_age_ns = kMaxAgeNs;
  lcm::CommandReceiver receiver(transport, ring, config, [&now_ns] { return now_ns; });
  receiver.note_daemon_time(now_ns);

  // (client, channel) -> (last accepted seq, newest daemon time it echoed)
  std::map<std::pair<std::string, int>, std::pair<std::int64_t, std::int64_t>> last_seq;
  std::size_t at = 1;
  int records = 0;
  while (at + 3 <= size && records++ < 64) {
    const std::uint8_t op = data[at];
    std::size_t len = static_cast<std::size_t>(data[at + 1]) | (static_cast<std::size_t>(data[at + 2]) << 8);
    at += 3;
    if (len > 1024) len = 1024;
    if (len > size - at) len = size - at;
    std::vector<std::uint8_t> bytes(data + at, data + at + len);
    at += len;

    static constexpr std::array<std::int64_t, 4> kAdvance{0, 10'000'000, 150'000'000, 6'000'000'000};
    now_ns += kAdvance[(op >> 4) & 3];
    receiver.note_daemon_time(now_ns);

    const bool task = (op & 1) != 0;
    const std::string_view type_channel = task ? lcm::kTaskChannel : lcm::kTeleopChannel;
    const bool swap = (op & 8) != 0;
    const std::string_view channel = swap ? (task ? lcm::kTeleopChannel : lcm::kTaskChannel) : type_channel;
    const bool wrong = (op & 0x40) != 0;
    const Fields before = task ? fields_of<exc::task_cmd_t>(bytes) : fields_of<exc::teleop_cmd_t>(bytes);
    const lcm::Key& key = key_for(before.client, wrong);
    if ((op & 2) != 0) {
      if (task) {
        (void)stamp<exc::task_cmd_t>(bytes, now_ns, key, channel);
      } else {
        (void)stamp<exc::teleop_cmd_t>(bytes, now_ns, key, channel);
      }
    } else if ((op & 4) != 0) {
      sign_raw(key, channel, bytes);
    }

    const lcm::GateCounts c0 = receiver.counts().gate;
    check(transport.publish(channel, bytes));
    check(receiver.poll(0) >= 0);
    const lcm::GateCounts c1 = receiver.counts().gate;
    check(events(c1) == events(c0) + 1);  // counted exactly once
    const bool got_teleop = c1.accepted_teleop == c0.accepted_teleop + 1;
    const bool got_task = c1.accepted_task == c0.accepted_task + 1;

    lcm::TeleopCommand tc;
    lcm::TaskCommand kc;
    const bool read_teleop = receiver.try_read(tc);
    const bool read_task = receiver.try_read(kc);
    check(read_teleop == got_teleop);
    check(read_task == got_task);
    check(!receiver.try_read(kc));
    if (!got_teleop && !got_task) continue;

    // Accepted: judged independently of the gate.
    const bool is_task = got_task;
    check(channel == (is_task ? lcm::kTaskChannel : lcm::kTeleopChannel));
    const Fields f = is_task ? fields_of<exc::task_cmd_t>(bytes) : fields_of<exc::teleop_cmd_t>(bytes);
    check(f.decoded);
    check(printable_id(f.client));
    const lcm::Key* k = ring.find(f.client);
    check(k != nullptr && reverifies(*k, channel, bytes));
    check(f.session == kSession);
    check(f.daemon_time_ns <= now_ns && f.daemon_time_ns >= now_ns - kMaxAgeNs);
    check(f.seq <= now_ns / 1000 + lcm::CommandGate::kMaxSeqLeadUs);
    // A client whose every command is stale may have been evicted from the gate's table (and
    // its seq space re-opened: command_gate.hpp); otherwise its seq only grows.
    auto& [last, last_echo_ns] = last_seq[{f.client, is_task ? 1 : 0}];
    check(last == 0 || f.seq > last || now_ns - last_echo_ns > kMaxAgeNs);
    last = f.seq;
    last_echo_ns = std::max(last_echo_ns, f.daemon_time_ns);
    if (is_task) {
      check(kc.seq == f.seq && kc.client.view() == f.client && kc.receive_time_ns == now_ns);
      check(kc.num_params >= 0 && static_cast<std::size_t>(kc.num_params) <= kc.params.size());
      for (std::int32_t i = 0; i < kc.num_params; ++i)
        check(std::isfinite(kc.params[static_cast<std::size_t>(i)]));
    } else {
      check(tc.seq == f.seq && tc.client.view() == f.client && tc.receive_time_ns == now_ns);
      for (const double a : tc.axes) check(std::isfinite(a) && a >= -1.0 && a <= 1.0);
    }

    // The same bytes again: a replay.
    check(transport.publish(channel, bytes));
    check(receiver.poll(0) >= 0);
    const lcm::GateCounts c2 = receiver.counts().gate;
    check(c2.of(lcm::DropReason::kReplayed) == c1.of(lcm::DropReason::kReplayed) + 1);
    check(events(c2) == events(c1) + 1);
    check(!receiver.try_read(tc) && !receiver.try_read(kc));
  }
  return 0;
}
