// StatePublisher: wait-free handoff from the loop, publishing on a thread of its own.
#include "exc/lcm/state_publisher.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>

#include "exc/lcm/command_receiver.hpp"  // monotonic_now_ns

namespace exc::lcm {

namespace {

static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t) &&
                  std::atomic<std::uint32_t>::is_always_lock_free,
              "the futex word must be a plain 32-bit atomic");

std::uint32_t* futex_word(std::atomic<std::uint32_t>& a) noexcept {
  return reinterpret_cast<std::uint32_t*>(&a);  // NOLINT: the documented way to futex on an atomic
}

}  // namespace

StatePublisher::StatePublisher(Transport& transport, PublisherConfig config)
    : transport_(transport), config_(std::move(config)) {}

StatePublisher::~StatePublisher() {
  stop();
}

void StatePublisher::wake() noexcept {
  // A FUTEX_WAKE is one non-blocking system call: the loop never waits for the publisher, and
  // unlike a condition variable there is no mutex for the loop to contend on.
  generation_.fetch_add(1, std::memory_order_release);
  ::syscall(SYS_futex, futex_word(generation_), FUTEX_WAKE_PRIVATE, 1, nullptr, nullptr, 0);
}

bool StatePublisher::try_publish(const ArmStateSnapshot& snapshot) noexcept {
  const bool fresh = state_.write(snapshot);
  if (!fresh) skipped_.fetch_add(1, std::memory_order_relaxed);
  wake();
  return fresh;
}

bool StatePublisher::try_publish(const TaskStatusSnapshot& snapshot) noexcept {
  const bool fresh = status_.write(snapshot);
  if (!fresh) skipped_.fetch_add(1, std::memory_order_relaxed);
  wake();
  return fresh;
}

bool StatePublisher::try_publish(const GuidanceSnapshot& snapshot) noexcept {
  const bool fresh = guidance_.write(snapshot);
  if (!fresh) skipped_.fetch_add(1, std::memory_order_relaxed);
  wake();
  return fresh;
}

void StatePublisher::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void StatePublisher::stop() {
  if (!running_.exchange(false)) return;
  wake();
  if (thread_.joinable()) thread_.join();
}

bool StatePublisher::drain(bool& have_status, TaskStatusSnapshot& status, std::int64_t& status_seq) {
  bool any = false;
  ArmStateSnapshot snapshot;
  if (state_.try_read(snapshot)) {
    exc::arm_state_t msg;
    to_lcm(snapshot, msg);
    (publish_message(transport_, config_.state_channel, msg) ? state_published_ : publish_failures_)
        .fetch_add(1, std::memory_order_relaxed);
    any = true;
  }
  if (GuidanceSnapshot g; guidance_.try_read(g)) {
    exc::guidance_t msg;
    to_lcm(g, msg);
    (publish_message(transport_, config_.guidance_channel, msg) ? guidance_published_ : publish_failures_)
        .fetch_add(1, std::memory_order_relaxed);
    any = true;
  }
  if (status_.try_read(status)) {
    have_status = true;
    exc::task_status_t msg;
    to_lcm(status, ++status_seq, msg);
    (publish_message(transport_, config_.task_status_channel, msg) ? status_published_ : publish_failures_)
        .fetch_add(1, std::memory_order_relaxed);
    any = true;
  }
  return any;
}

void StatePublisher::run() {
  TaskStatusSnapshot status;
  bool have_status = false;
  std::int64_t status_seq = 0;
  std::int64_t last_status_ns = monotonic_now_ns();
  for (;;) {
    const std::uint32_t seen = generation_.load(std::memory_order_acquire);
    const std::uint64_t status_before = status_published_.load(std::memory_order_relaxed);
    drain(have_status, status, status_seq);
    const std::int64_t now = monotonic_now_ns();
    if (status_published_.load(std::memory_order_relaxed) != status_before) {
      last_status_ns = now;
    } else if (have_status && now - last_status_ns >= config_.status_period_ns) {
      // 5 Hz keep-alive of the latest task status, so late joiners and lcm-spy see it.
      exc::task_status_t msg;
      to_lcm(status, ++status_seq, msg);
      (publish_message(transport_, config_.task_status_channel, msg) ? status_published_ : publish_failures_)
          .fetch_add(1, std::memory_order_relaxed);
      last_status_ns = now;
    }
    if (!running_.load(std::memory_order_acquire)) {
      drain(have_status, status, status_seq);  // what the loop handed over before stop()
      return;
    }
    const std::int64_t wait_ns =
        have_status ? std::max<std::int64_t>(1, last_status_ns + config_.status_period_ns - now)
                    : config_.status_period_ns;
    timespec timeout{static_cast<time_t>(wait_ns / 1'000'000'000),
                     static_cast<long>(wait_ns % 1'000'000'000)};
    // Sleeps only if nothing was handed over since `seen` was read (no lost wake-up).
    ::syscall(SYS_futex, futex_word(generation_), FUTEX_WAIT_PRIVATE, seen, &timeout, nullptr, 0);
  }
}

PublisherCounts StatePublisher::counts() const noexcept {
  PublisherCounts c;
  c.state_published = state_published_.load(std::memory_order_relaxed);
  c.status_published = status_published_.load(std::memory_order_relaxed);
  c.guidance_published = guidance_published_.load(std::memory_order_relaxed);
  c.skipped = skipped_.load(std::memory_order_relaxed);
  c.publish_failures = publish_failures_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace exc::lcm
