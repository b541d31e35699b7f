#include "plant_thread_bus.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>

#include "pacer.hpp"

namespace exc::daemon {
namespace {

can::TimeSource& own_time_of(can::CanBus& bus) {
  can::TimeSource* t = bus.own_time();
  if (t == nullptr) throw std::invalid_argument("PlantThreadBus: the bus carries no time of its own");
  return *t;
}

}  // namespace

PlantThreadBus::PlantThreadBus(std::unique_ptr<can::CanBus> inner, std::int64_t step_ns)
    : inner_(inner ? std::move(inner) : throw std::invalid_argument("PlantThreadBus: no bus")),
      inner_time_(own_time_of(*inner_)),
      step_ns_(step_ns > 0 ? step_ns : throw std::invalid_argument("PlantThreadBus: step must be > 0")) {
  state_.store(static_cast<std::uint8_t>(inner_->state()));
}

PlantThreadBus::~PlantThreadBus() {
  stop();
}

void PlantThreadBus::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  // The world's time starts as CLOCK_MONOTONIC now: plant time + base = the world instant.
  const std::int64_t base = monotonic_ns() - inner_time_.now_ns();
  world_reached_ns_.store(inner_time_.now_ns() + base, std::memory_order_release);
  thread_ = std::thread([this, base] { run(base); });
}

std::int64_t PlantThreadBus::WorldTime::now_ns() const noexcept {
  // Slips first: the plant stores them after the steps they follow (see world_reached_ns_).
  const std::int64_t slipped = bus_.slipped_ns_.load(std::memory_order_acquire);
  const std::int64_t reached = bus_.world_reached_ns_.load(std::memory_order_acquire);
  std::int64_t w = monotonic_ns() - slipped;  // the world's time while the plant keeps up
  // Two steps of lateness are the plant thread's ordinary wake-up; beyond them it stands still,
  // and so does the world, for kMaxPauseNs at most.
  const std::int64_t lag = w - reached - 2 * bus_.step_ns_;
  if (lag > 0) w -= std::min(lag, kMaxPauseNs);
  // A slip taken after a pause moves the estimate back by up to the grace: hold the clock instead.
  last_ns_ = std::max(last_ns_, w);
  return last_ns_;
}

void PlantThreadBus::stop() noexcept {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  thread_.join();
  apply_commands();  // the last frames the loop sent (a shutdown's neutral) still reach the plant
}

bool PlantThreadBus::set_realtime_priority(int priority) noexcept {
  if (!thread_.joinable()) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp) == 0;
}

void PlantThreadBus::apply_commands() noexcept {
  can::CanFrame f;
  while (to_plant_.try_pop(f)) (void)inner_->send(f);  // the inner bus counts its own refusals
}

void PlantThreadBus::hand_over_frames(std::int64_t arrival) noexcept {
  std::array<can::CanFrame, 64> batch{};
  for (;;) {
    const std::size_t n = inner_->drain(batch);
    for (std::size_t i = 0; i < n; ++i) {
      can::CanFrame f = batch[i];
      f.timestamp_ns = arrival;
      if (!to_loop_.try_push(f)) rx_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
    if (n < batch.size()) break;
  }
}

void PlantThreadBus::run(std::int64_t base_ns) noexcept {
  // The plant's time is locked to CLOCK_MONOTONIC: plant time + offset = the wall-clock instant
  // it stands for (offset - base_ns = the time slipped so far); plant time + base_ns = the world's.
  // Deadlines are absolute, so a late wake-up does not drift the schedule.
  std::int64_t offset = base_ns;
  while (!stop_.load(std::memory_order_acquire)) {
    const std::int64_t deadline = offset + inner_time_.now_ns() + step_ns_;
    sleep_until_ns(deadline);
    if (const std::int64_t stall = stall_once_ns_.exchange(0, std::memory_order_acq_rel); stall > 0)
      sleep_until_ns(monotonic_ns() + stall);
    const std::int64_t now = monotonic_ns();
    const std::int64_t late = now - deadline;
    if (late > step_ns_) late_wakeups_.fetch_add(1, std::memory_order_relaxed);
    if (late > max_lateness_ns_.load(std::memory_order_relaxed))
      max_lateness_ns_.store(late, std::memory_order_relaxed);
    int taken = 0;
    while (inner_time_.now_ns() + offset + step_ns_ <= now && taken < kMaxCatchUpSteps) {
      apply_commands();
      inner_time_.advance(step_ns_);
      const std::int64_t world = inner_time_.now_ns() + base_ns;
      hand_over_frames(world);
      world_reached_ns_.store(world, std::memory_order_release);
      ++taken;
    }
    steps_.fetch_add(taken, std::memory_order_relaxed);
    const std::int64_t behind = now - (inner_time_.now_ns() + offset);
    if (behind >= step_ns_) {
      // Too far behind to catch up without racing: the plant's time gives the rest up.
      offset += behind;
      slips_.fetch_add(1, std::memory_order_relaxed);
      slipped_ns_.fetch_add(behind, std::memory_order_release);
    }
    const can::BusStats s = inner_->stats();
    inner_tx_errors_.store(s.tx_errors, std::memory_order_relaxed);
    inner_rx_dropped_.store(s.rx_dropped, std::memory_order_relaxed);
    error_frames_.store(s.error_frames, std::memory_order_relaxed);
    state_.store(static_cast<std::uint8_t>(inner_->state()), std::memory_order_release);
  }
}

can::IoStatus PlantThreadBus::send(const can::CanFrame& frame) noexcept {
  if (state() == can::BusState::kBusOff) return can::IoStatus::kError;
  if (!to_plant_.try_push(frame)) {
    tx_dropped_.fetch_add(1, std::memory_order_relaxed);
    return can::IoStatus::kWouldBlock;
  }
  tx_frames_.fetch_add(1, std::memory_order_relaxed);
  return can::IoStatus::kOk;
}

can::IoStatus PlantThreadBus::receive(can::CanFrame& frame, std::int64_t timeout_ns) noexcept {
  const std::int64_t until = monotonic_ns() + std::max<std::int64_t>(timeout_ns, 0);
  for (;;) {
    if (to_loop_.try_pop(frame)) {
      rx_frames_.fetch_add(1, std::memory_order_relaxed);
      return can::IoStatus::kOk;
    }
    const std::int64_t now = monotonic_ns();
    if (now >= until) return can::IoStatus::kTimeout;
    sleep_until_ns(std::min(now + 100'000, until));
  }
}

std::size_t PlantThreadBus::drain(std::span<can::CanFrame> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && to_loop_.try_pop(out[n])) ++n;
  rx_frames_.fetch_add(n, std::memory_order_relaxed);
  return n;
}

can::BusStats PlantThreadBus::stats() const noexcept {
  can::BusStats s;
  s.rx_frames = rx_frames_.load(std::memory_order_relaxed);
  s.tx_frames = tx_frames_.load(std::memory_order_relaxed);
  s.tx_dropped = tx_dropped_.load(std::memory_order_relaxed);
  s.tx_errors = inner_tx_errors_.load(std::memory_order_relaxed);
  s.rx_dropped =
      rx_dropped_.load(std::memory_order_relaxed) + inner_rx_dropped_.load(std::memory_order_relaxed);
  s.error_frames = error_frames_.load(std::memory_order_relaxed);
  return s;
}

PlantThreadStats PlantThreadBus::plant_stats() const noexcept {
  PlantThreadStats s;
  s.steps = steps_.load(std::memory_order_relaxed);
  s.late_wakeups = late_wakeups_.load(std::memory_order_relaxed);
  s.slips = slips_.load(std::memory_order_relaxed);
  s.slipped_ns = slipped_ns_.load(std::memory_order_relaxed);
  s.max_lateness_ns = max_lateness_ns_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace exc::daemon
