// Proves the loop-side calls allocate nothing: StatePublisher::try_publish and
// CommandReceiver::try_read / post_verdict, while both LCM threads run and allocate on their own
// threads.
//
// malloc and friends are interposed in this test binary (glibc exports __libc_malloc & co.), and
// allocations are counted per thread, so only the calling ("loop") thread's count is checked.
// This sees every allocation: operator new, C code in liblcm / glib, strdup, ...
#include <gtest/gtest.h>
#include <malloc.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "exc/lcm/command_receiver.hpp"
#include "exc/lcm/state_publisher.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define EXC_NO_INTERPOSE 1  // ASan owns malloc
#endif

namespace {
thread_local std::size_t t_allocations = 0;
}

#ifndef EXC_NO_INTERPOSE
extern "C" {
// glibc's own allocator entry points: reserved names, but the only way to forward to it.
// NOLINTBEGIN(bugprone-reserved-identifier)
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
// NOLINTEND(bugprone-reserved-identifier)

void* malloc(std::size_t n) {
  ++t_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  ++t_allocations;
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  ++t_allocations;
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) {
  ++t_allocations;
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  ++t_allocations;
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  ++t_allocations;
  *out = __libc_memalign(align, n);
  return *out != nullptr ? 0 : ENOMEM;
}
}
#endif

namespace exc::lcm {
namespace {

TEST(Handoff, CounterSeesAllocations) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  const std::size_t before = t_allocations;
  auto* p = new std::vector<int>(100);
  delete p;
  void* c = std::malloc(10);
  std::free(c);
  EXPECT_GE(t_allocations - before, 3u);  // the guard can fail: it is not a tautology
}

TEST(Handoff, LoopSideCallsDoNotAllocate) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  const Key key = Key::generate();
  LcmTransport lcm("memq://");
  CommandReceiver rx(lcm, key);
  StatePublisher pub(lcm);
  std::uint64_t states_seen = 0;
  subscribe_message<exc::arm_state_t>(lcm, kStateChannel, [&](const exc::arm_state_t&) { ++states_seen; });
  constexpr std::int64_t kDaemonTime = 1'000'000;  // the "loop"'s time; the client echoes it
  rx.note_daemon_time(kDaemonTime);
  rx.start();
  pub.start();

  // A client on another thread: enable, then teleop at about 1 kHz.
  std::atomic<bool> stop{false};
  std::thread client([&] {
    exc::task_cmd_t en{};
    en.seq = 1;
    en.client_id = "A";
    en.session_id = rx.session_id();
    en.daemon_time_ns = kDaemonTime;
    en.kind = exc::task_cmd_t::KIND_ENABLE;
    sign(key, kTaskChannel, en);
    publish_message(lcm, kTaskChannel, en);
    for (std::int64_t seq = 1; !stop.load(); ++seq) {
      exc::teleop_cmd_t t{};
      t.seq = seq;
      t.client_id = "A";
      t.session_id = rx.session_id();
      t.daemon_time_ns = kDaemonTime;
      t.mode = exc::teleop_cmd_t::MODE_JOINT;
      t.deadman = true;
      t.axes[0] = 0.5;
      sign(key, kTeleopChannel, t);
      publish_message(lcm, kTeleopChannel, t);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });

  // The "loop": 300 cycles, each reading commands and handing over a snapshot.
  ArmStateSnapshot snapshot;
  TeleopCommand teleop;
  TaskCommand task;
  std::size_t teleops = 0, tasks = 0;
  std::size_t loop_allocations = 0;
  for (int cycle = 0; cycle < 300; ++cycle) {
    const std::size_t before = t_allocations;
    rx.note_daemon_time(kDaemonTime);
    if (rx.try_read(teleop)) ++teleops;
    while (rx.try_read(task)) {
      ++tasks;
      // The verdict goes back as the daemon's loop sends it (the receiver thread answers).
      CommandVerdict v;
      v.client = task.client;
      v.seq = task.seq;
      v.kind = task.kind;
      v.set_reason("accepted");
      rx.post_verdict(v);
    }
    snapshot.seq = cycle;
    snapshot.theta[0] = teleop.axes[0];
    snapshot.set_fault_text("ok");
    pub.try_publish(snapshot);
    loop_allocations += t_allocations - before;
    std::this_thread::sleep_for(std::chrono::microseconds(1000));
  }
  stop = true;
  client.join();
  pub.stop();
  rx.stop();
  while (lcm.handle(0) > 0) {
  }

  EXPECT_EQ(loop_allocations, 0u);
  // The handoff really carried traffic while we counted (else the test proves nothing).
  EXPECT_EQ(tasks, 1u);
  // Answers (the task's and the teleop stream's) were signed and published off the loop thread.
  EXPECT_GE(rx.counts().replies_sent, 2u);
  EXPECT_EQ(rx.counts().verdicts_lost, 0u);
  EXPECT_GT(teleops, 20u);
  EXPECT_GT(states_seen, 30u);
}

}  // namespace
}  // namespace exc::lcm
