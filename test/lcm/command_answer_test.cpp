// The command path's answers (EXC_REPLY) and what a station believes, in process: exc-teleop's
// CommandStream and the daemon's real CommandReceiver (its CommandGate) on one in-memory bus,
// with a stand-in for the loop that reads the mailboxes, answers every task it reads and
// publishes EXC_STATE each time the bus is pumped (one 10 ms daemon cycle per pump).
//
//  - every validly signed command is answered, signed with the station's key; unsigned, badly
//    signed and unknown clients' commands get no answer;
//  - a refused teleop stream is told why, at most every quarter of the teleop timeout;
//  - exc-teleop's stream numbers its samples contiguously: nothing lost counts 0 lost (it counted
//    the seq stride, millions), samples really lost are counted, and a station that is not in
//    control is no "drop" of the flood indicator;
//  - forged EXC_STATE (another session id, a daemon time far ahead) neither locks a running
//    station out nor swallows a one-shot stop.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "command_stream.hpp"
#include "exc/arm_state_t.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/lcm/auth.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/transport.hpp"

namespace exc::lcm {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int8_t kResultAccepted = exc::command_reply_t::RESULT_ACCEPTED;
constexpr std::int8_t kResultNotController = exc::command_reply_t::RESULT_NOT_CONTROLLER;
constexpr std::int8_t kResultReplayed = exc::command_reply_t::RESULT_REPLAYED;
constexpr std::int8_t kVersion = exc::command_reply_t::VERSION;

/// The in-memory bus; every handle() also runs one cycle of the stand-in daemon (cycle), so a
/// station that pumps the bus while it waits for an answer drives the daemon too. drop_teleop
/// makes the next N teleop samples vanish on the way (a lossy network).
class DaemonBus final : public Transport {
 public:
  bool publish(std::string_view channel, std::span<const std::uint8_t> bytes) override {
    if (channel == kTeleopChannel && drop_teleop > 0) {
      --drop_teleop;
      return true;  // sent, and lost on the way
    }
    return bus.publish(channel, bytes);
  }
  void subscribe(std::string_view channel, RawHandler handler) override {
    bus.subscribe(channel, std::move(handler));
  }
  int handle(int timeout_ms) override {
    const int n = bus.handle(0);
    if (cycle) cycle();
    if (n == 0 && timeout_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return n;
  }
  InMemoryTransport bus;
  std::function<void()> cycle;
  int drop_teleop = 0;
};

KeyRing ring(const Key& op, const Key& op2) {
  KeyRing r;
  r.add("op", op);
  r.add("op2", op2);
  return r;
}

struct Rig {
  Rig() {
    bus.cycle = [this] { daemon_cycle(); };
    bus.subscribe(kReplyChannel, [this](std::string_view, std::span<const std::uint8_t> b) {
      replies.emplace_back(b.begin(), b.end());
    });
  }

  /// One daemon cycle: time advances 10 ms, the loop reads and answers, EXC_STATE goes out (and,
  /// while forging, an attacker's EXC_STATE right after it).
  void daemon_cycle() {
    now += 10 * kMs;
    TeleopCommand t;
    while (rx.try_read(t)) ++teleop_read;
    TaskCommand k;
    while (rx.try_read(k)) {
      tasks_read.push_back(k);
      CommandVerdict v;
      v.client = k.client;
      v.seq = k.seq;
      v.kind = k.kind;
      v.result = ReplyResult::kAccepted;
      v.set_reason("done");
      rx.post_verdict(v);
    }
    rx.answer_verdicts();
    rx.note_daemon_time(now);
    exc::arm_state_t s{};
    s.time_ns = now;
    s.session_id = rx.session_id();
    publish_message(bus.bus, kStateChannel, s);
    if (forge) {
      exc::arm_state_t f{};
      f.time_ns = forged_time;
      f.session_id = forged_session != 0 ? forged_session : rx.session_id();
      publish_message(bus.bus, kStateChannel, f);
    }
  }
  /// Pumps the bus n times (n daemon cycles).
  void pump(int n = 1) {
    for (int i = 0; i < n; ++i) bus.handle(0);
  }
  /// The replies received so far that verify with key, decoded.
  std::vector<exc::command_reply_t> verified(const Key& key) const {
    std::vector<exc::command_reply_t> out;
    for (const auto& b : replies) {
      exc::command_reply_t m;
      if (verify_received(key, kReplyChannel, b) && decode_message(b, m)) out.push_back(m);
    }
    return out;
  }

  DaemonBus bus;
  Key op_key = Key::generate();
  Key op2_key = Key::generate();
  std::int64_t now = 5'000 * kMs;
  CommandReceiver rx{bus, ring(op_key, op2_key), ReceiverConfig{}, [this] { return now; }};
  std::vector<std::vector<std::uint8_t>> replies;
  std::vector<TaskCommand> tasks_read;
  int teleop_read = 0;
  bool forge = false;
  std::int64_t forged_session = 0;  // 0: the real one
  std::int64_t forged_time = 0;
};

/// exc-teleop's station on the rig's bus, fed as teleop_main.cpp feeds it.
struct Station {
  Station(Rig& r, const Key& key, const std::string& id) : stream(r.bus, key, id) {
    subscribe_message<exc::arm_state_t>(r.bus, kStateChannel,
                                        [this](const exc::arm_state_t& m) { stream.on_state(m); });
    r.bus.subscribe(kReplyChannel,
                    [this](std::string_view, std::span<const std::uint8_t> b) { stream.on_reply(b); });
  }
  teleop::TaskOutcome task(std::int8_t kind, exc::command_reply_t& answer) {
    exc::task_cmd_t m{};
    m.kind = kind;
    std::string why;
    return stream.send_and_wait(m, answer, why);
  }
  teleop::CommandStream stream;
};

teleop::TeleopSample centred() {
  teleop::TeleopSample s;
  s.deadman = true;
  return s;
}

TEST(CommandAnswers, EveryValidlySignedTaskIsAnsweredAndNothingElse) {
  Rig r;
  r.pump();
  const auto task = [&](const std::string& client, std::int64_t seq, std::int8_t kind, const Key* key) {
    exc::task_cmd_t m{};
    m.seq = seq;
    m.client_id = client;
    m.session_id = r.rx.session_id();
    m.daemon_time_ns = r.now;
    m.kind = kind;
    if (key != nullptr) sign(*key, kTaskChannel, m);
    publish_message(r.bus.bus, kTaskChannel, m);
    r.pump(2);
  };
  const Key stranger = Key::generate();
  task("op", 10, exc::task_cmd_t::KIND_ENABLE, nullptr);       // unsigned
  task("op", 11, exc::task_cmd_t::KIND_ENABLE, &stranger);     // bad MAC
  task("op2", 12, exc::task_cmd_t::KIND_ENABLE, &r.op_key);    // op's key, op2's name: bad MAC
  task("ghost", 13, exc::task_cmd_t::KIND_ENABLE, &stranger);  // no key for this client
  EXPECT_TRUE(r.replies.empty()) << r.replies.size() << " answers to commands that are not validly signed";
  EXPECT_EQ(r.rx.counts().gate.dropped_total(), 4u);

  task("op2", 20, exc::task_cmd_t::KIND_ENABLE, &r.op2_key);  // accepted: the loop answers
  task("op", 21, exc::task_cmd_t::KIND_ENABLE, &r.op_key);    // refused by the gate: op2 holds control
  ASSERT_EQ(r.replies.size(), 2u);
  const auto to_op2 = r.verified(r.op2_key);
  const auto to_op = r.verified(r.op_key);
  ASSERT_EQ(to_op2.size(), 1u);  // each answer is signed with its station's own key
  ASSERT_EQ(to_op.size(), 1u);
  EXPECT_EQ(to_op2[0].client_id, "op2");
  EXPECT_EQ(to_op2[0].channel, kTaskChannel);
  EXPECT_EQ(to_op2[0].seq, 20);
  EXPECT_EQ(int{to_op2[0].kind}, int{exc::task_cmd_t::KIND_ENABLE});
  EXPECT_EQ(to_op2[0].result, kResultAccepted);
  EXPECT_EQ(to_op2[0].reason, "done");
  EXPECT_EQ(to_op2[0].session_id, r.rx.session_id());
  EXPECT_EQ(to_op2[0].version, kVersion);
  EXPECT_EQ(to_op[0].seq, 21);
  EXPECT_EQ(to_op[0].result, kResultNotController);
  EXPECT_EQ(to_op[0].reason, "refused: client 'op2' holds control");
  EXPECT_GT(to_op[0].time_ns, 0);

  task("op", 22, exc::task_cmd_t::KIND_ENABLE, &r.op_key);   // a replay of nothing: a fresh refusal
  task("op", 22, exc::task_cmd_t::KIND_DISABLE, &r.op_key);  // seq 22 again: replayed
  const auto more = r.verified(r.op_key);
  ASSERT_EQ(more.size(), 3u);
  EXPECT_EQ(more.back().result, kResultReplayed);
}

TEST(CommandAnswers, ARefusedTeleopStreamIsToldWhyAtAQuarterOfTheTimeout) {
  Rig r;
  Station st(r, r.op_key, "op");
  r.pump(2);
  // 1 s at 50 Hz from a station that does not hold control.
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(st.stream.send(centred()));
    r.pump(2);
  }
  const auto answers = r.verified(r.op_key);
  // One every 50 ms (a quarter of the 200 ms teleop timeout): about 20, never one per sample.
  EXPECT_GE(answers.size(), 15u);
  EXPECT_LE(answers.size(), 22u);
  for (const auto& a : answers) {
    EXPECT_EQ(a.channel, kTeleopChannel);
    EXPECT_EQ(a.result, kResultNotController);
    EXPECT_EQ(a.reason, "refused: nobody holds control (enable first)");
  }
  ASSERT_TRUE(st.stream.last_teleop_answer());
  EXPECT_EQ(st.stream.last_teleop_answer()->result, kResultNotController);
  // Once in control, the next sample's answer comes at once: the result changed.
  exc::command_reply_t a;
  ASSERT_EQ(st.task(exc::task_cmd_t::KIND_ENABLE, a), teleop::TaskOutcome::kAccepted);
  const std::size_t before = r.verified(r.op_key).size();
  ASSERT_TRUE(st.stream.send(centred()));
  r.pump(2);
  const auto after = r.verified(r.op_key);
  ASSERT_EQ(after.size(), before + 1);
  EXPECT_EQ(after.back().result, kResultAccepted);
}

TEST(CommandLoss, AContiguousStreamLosesNothingAndRealLossesAreCounted) {
  Rig r;
  Station st(r, r.op_key, "op");
  r.pump(2);
  // 1 s of samples before the enable: an idle station, not a flood.
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(st.stream.send(centred()));
    r.pump(2);
  }
  exc::command_reply_t a;
  ASSERT_EQ(st.task(exc::task_cmd_t::KIND_ENABLE, a), teleop::TaskOutcome::kAccepted);
  // 6 s at 50 Hz with nothing lost (the daemon's time runs 20 ms per sample).
  for (int i = 0; i < 300; ++i) {
    ASSERT_TRUE(st.stream.send(centred()));
    r.pump(2);
  }
  GateCounts c = r.rx.counts().gate;
  EXPECT_EQ(c.lost_teleop, 0u) << "commands_lost counted the seq stride";
  EXPECT_EQ(c.of(DropReason::kNotController), 50u);
  EXPECT_EQ(c.dropped_abnormal(), 0u) << "samples before the enable counted as abnormal drops";
  EXPECT_EQ(c.accepted_teleop, 300u);
  // Now 7 samples vanish on the way, in two bursts.
  for (int i = 0; i < 100; ++i) {
    if (i == 20) r.bus.drop_teleop = 3;
    if (i == 60) r.bus.drop_teleop = 4;
    ASSERT_TRUE(st.stream.send(centred()));
    r.pump(2);
  }
  c = r.rx.counts().gate;
  EXPECT_EQ(c.lost_teleop, 7u);
  EXPECT_EQ(c.accepted_teleop, 393u);
  EXPECT_EQ(c.dropped_abnormal(), 0u);
}

TEST(ForgedState, DoesNotLockOutARunningStation) {
  Rig r;
  Station st(r, r.op_key, "op");
  r.pump(2);
  exc::command_reply_t a;
  ASSERT_EQ(st.task(exc::task_cmd_t::KIND_ENABLE, a), teleop::TaskOutcome::kAccepted);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(st.stream.send(centred()));
    r.pump(2);
  }
  ASSERT_TRUE(st.stream.session().verified());
  // An attacker publishes EXC_STATE after every real one: once another session id, once the real
  // session with a daemon time a day ahead.
  for (const std::int64_t session : {r.rx.session_id() + 1, std::int64_t{0}}) {
    r.forge = true;
    r.forged_session = session;
    r.forged_time = r.now + 86'400'000 * kMs;
    const std::uint64_t accepted = r.rx.counts().gate.accepted_teleop;
    for (int i = 0; i < 100; ++i) {
      ASSERT_TRUE(st.stream.send(centred()));
      r.pump(2);
    }
    const GateCounts c = r.rx.counts().gate;
    EXPECT_EQ(c.accepted_teleop - accepted, 100u) << "forged session " << session;
    EXPECT_EQ(c.dropped_abnormal(), 0u);
    EXPECT_EQ(st.stream.session().session_id(), r.rx.session_id());
  }
  // And its stop goes through.
  ASSERT_EQ(st.task(exc::task_cmd_t::KIND_DISABLE, a), teleop::TaskOutcome::kAccepted);
  EXPECT_EQ(r.tasks_read.back().kind, TaskKind::kDisable);
}

TEST(ForgedState, DoesNotSwallowAOneShotStop) {
  // A fresh station (`exc-teleop task disable`) that heard only forged EXC_STATE: its first
  // disable names the wrong session (or echoes a time far ahead); the daemon's signed answer
  // corrects it and the disable is sent again, and reaches the loop.
  for (const std::int64_t forged : {std::int64_t{1}, std::int64_t{0}}) {
    Rig r;
    r.forge = true;
    r.forged_session = forged == 0 ? 0 : r.rx.session_id() + 1;
    r.forged_time = r.now + 86'400'000 * kMs;
    Station st(r, r.op_key, "op");
    r.pump(2);
    ASSERT_TRUE(st.stream.session().heard());
    exc::command_reply_t a;
    ASSERT_EQ(st.task(exc::task_cmd_t::KIND_DISABLE, a), teleop::TaskOutcome::kAccepted)
        << "forged session " << r.forged_session << ": " << a.reason;
    ASSERT_FALSE(r.tasks_read.empty());
    EXPECT_EQ(r.tasks_read.back().kind, TaskKind::kDisable);
    EXPECT_EQ(a.session_id, r.rx.session_id());
    EXPECT_EQ(st.stream.session().session_id(), r.rx.session_id());
  }
}

TEST(ForgedState, AnswersToAnotherStationOrReplayedAnswersAreNotBelieved) {
  Rig r;
  Station op(r, r.op_key, "op");
  Station op2(r, r.op2_key, "op2");
  r.pump(2);
  exc::command_reply_t a;
  ASSERT_EQ(op2.task(exc::task_cmd_t::KIND_ENABLE, a), teleop::TaskOutcome::kAccepted);
  EXPECT_FALSE(op.stream.session().verified()) << "op believed an answer signed for op2";
  // A validly signed answer of op's (recorded in another daemon session, say) about a seq op has
  // not sent in this session answers nothing: neither its session nor its time is taken.
  ASSERT_EQ(op.task(exc::task_cmd_t::KIND_CANCEL, a), teleop::TaskOutcome::kAccepted);
  ASSERT_TRUE(op.stream.session().verified());
  exc::command_reply_t old = a;
  old.session_id = r.rx.session_id() + 7;
  old.time_ns = r.now + 86'400'000 * kMs;
  old.seq += 1000;
  sign(r.op_key, kReplyChannel, old);
  publish_message(r.bus.bus, kReplyChannel, old);
  r.pump(2);
  EXPECT_EQ(op.stream.session().session_id(), r.rx.session_id());
  EXPECT_LT(op.stream.session().daemon_time_ns(), old.time_ns);
}

TEST(StationKeys, RemovingAStationsKeyFileRevokesItAndItGetsNoAnswer) {
  // The shipped install: a key directory, one <client_id>.key per station (postinst, README).
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("exc_keys_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directory(dir);
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::replace);
  const Key op = Key::generate(), op2 = Key::generate();
  std::string error;
  ASSERT_TRUE(write_key_file((dir / "op.key").string(), op, error)) << error;
  ASSERT_TRUE(write_key_file((dir / "op2.key").string(), op2, error)) << error;
  std::optional<KeyRing> keys = load_keys(dir.string(), error);
  ASSERT_TRUE(keys) << error;
  ASSERT_TRUE(keys->per_client());

  DaemonBus bus;
  std::int64_t now = 5'000 * kMs;
  ReceiverConfig cfg;
  cfg.key_path = dir.string();
  CommandReceiver rx(bus, std::move(*keys), cfg, [&] { return now; });
  std::vector<std::vector<std::uint8_t>> replies;
  bus.subscribe(kReplyChannel, [&](std::string_view, std::span<const std::uint8_t> b) {
    replies.emplace_back(b.begin(), b.end());
  });
  rx.note_daemon_time(now);
  std::int64_t seq = 100;
  const auto enable = [&](const std::string& client, const Key& key) {
    exc::task_cmd_t m{};
    m.seq = ++seq;
    m.client_id = client;
    m.session_id = rx.session_id();
    m.daemon_time_ns = now;
    m.kind = exc::task_cmd_t::KIND_CANCEL;  // a stop: accepted from any station with a key
    sign(key, kTaskChannel, m);
    publish_message(bus.bus, kTaskChannel, m);
    bus.bus.handle(0);
    TaskCommand k;
    const bool read = rx.try_read(k);
    bus.bus.handle(0);
    return read;
  };
  EXPECT_TRUE(enable("op", op));
  EXPECT_TRUE(enable("op2", op2));
  // A station cannot sign as another: op's key under op2's name is refused, unanswered.
  const std::size_t before = replies.size();
  EXPECT_FALSE(enable("op2", op));
  EXPECT_EQ(replies.size(), before);
  EXPECT_EQ(rx.counts().gate.of(DropReason::kBadMac), 1u);

  fs::remove(dir / "op2.key");
  ASSERT_TRUE(rx.reload_keys());
  EXPECT_TRUE(enable("op", op));
  EXPECT_FALSE(enable("op2", op2)) << "a removed key still signs";
  EXPECT_EQ(rx.counts().gate.of(DropReason::kUnknownClient), 1u);
  EXPECT_EQ(replies.size(), before) << "a revoked station was answered";
  // The last key gone: nothing loads, every command is refused (fail closed).
  fs::remove(dir / "op.key");
  EXPECT_FALSE(rx.reload_keys());
  EXPECT_FALSE(enable("op", op));
  EXPECT_EQ(rx.counts().key_reload_failures, 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace exc::lcm
