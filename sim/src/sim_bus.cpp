#include "exc/sim/sim_bus.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "exc/can/bus_registry.hpp"

namespace exc::sim {
namespace {

using exc::can::CanFrame;
using exc::can::IoStatus;

// Independent, reproducible streams per consumer of randomness.
std::uint64_t stream(std::uint64_t seed, std::uint64_t k) {
  return seed * 0x9E3779B97F4A7C15ull + k * 0xD1B54A32D192ED03ull + 1;
}

std::array<Inclinometer, kSensors> make_sensors(const PlantConfig& c, std::uint64_t seed) {
  return {Inclinometer(c.sensors[0], c.inclinometer, stream(seed, 1)),
          Inclinometer(c.sensors[1], c.inclinometer, stream(seed, 2)),
          Inclinometer(c.sensors[2], c.inclinometer, stream(seed, 3)),
          Inclinometer(c.sensors[3], c.inclinometer, stream(seed, 4))};
}

}  // namespace

SimBus::SimBus(const std::string& plant_file, std::uint64_t seed) : SimBus(load_plant(plant_file), seed) {}

SimBus::SimBus(PlantConfig plant, std::uint64_t seed)
    : plant_(std::make_unique<Plant>(std::move(plant))),
      plc_(static_cast<std::int64_t>(plant_->config().plc_watchdog_ms) * 1'000'000,
           static_cast<std::int64_t>(plant_->config().plc_status_period_ms) * 1'000'000, 3'500'000),
      sensors_(make_sensors(plant_->config(), seed)),
      fault_rng_(stream(seed, 5)) {
  reset_sensors();
}

SimBus::~SimBus() = default;

void SimBus::reset_sensors() noexcept {
  // At rest the accelerometers read gravity alone; the plant has no meaningful acceleration yet.
  for (int i = 0; i < kSensors; ++i) sensors_[i].reset(plant_->static_specific_force(i));
}

void SimBus::set_pose(const std::array<double, kJoints>& theta_rad) noexcept {
  plant_->set_pose(theta_rad);
  plant_->set_duty(plc_.applied_duty());
  reset_sensors();
}

bool SimBus::apply_faults(FrameDirection dir, CanFrame& f) noexcept {
  const auto k = static_cast<std::size_t>(dir);
  if (drop_p_[k] > 0.0 && fault_rng_.uniform() < drop_p_[k]) return false;
  if (corrupt_p_[k] > 0.0 && fault_rng_.uniform() < corrupt_p_[k] && f.len > 0) {
    const auto bit = static_cast<unsigned>(fault_rng_.next() % (8u * f.len));
    f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1u << (bit % 8)));
  }
  return true;
}

IoStatus SimBus::send(const CanFrame& frame) noexcept {
  if (bus_state_ == exc::can::BusState::kBusOff) {
    ++stats_.tx_errors;
    return IoStatus::kError;
  }
  ++stats_.tx_frames;
  CanFrame f = frame;
  if (!apply_faults(FrameDirection::kToPlc, f)) return IoStatus::kOk;  // lost on the wire
  plc_.on_frame(f, now_ns_);
  plant_->set_duty(plc_.applied_duty());
  return IoStatus::kOk;
}

void SimBus::enqueue(CanFrame f) noexcept {
  if (bus_state_ == exc::can::BusState::kBusOff) return;
  if (!apply_faults(FrameDirection::kToDaemon, f)) return;
  if (size_ == kQueueCapacity) {  // nobody is reading: lose the oldest, as a full socket would
    head_ = (head_ + 1) % kQueueCapacity;
    --size_;
    ++stats_.rx_dropped;
  }
  // Insertion from the back keeps arrival order; frames arrive nearly in order, so this moves
  // at most a few entries.
  std::size_t pos = size_;
  while (pos > 0) {
    const CanFrame& prev = queue_[(head_ + pos - 1) % kQueueCapacity];
    if (prev.timestamp_ns <= f.timestamp_ns) break;
    queue_[(head_ + pos) % kQueueCapacity] = prev;
    --pos;
  }
  queue_[(head_ + pos) % kQueueCapacity] = f;
  ++size_;
}

IoStatus SimBus::receive(CanFrame& frame, std::int64_t /*timeout_ns*/) noexcept {
  if (size_ == 0 || queue_[head_].timestamp_ns > now_ns_) return IoStatus::kTimeout;
  frame = queue_[head_];
  head_ = (head_ + 1) % kQueueCapacity;
  --size_;
  ++stats_.rx_frames;
  return IoStatus::kOk;
}

std::size_t SimBus::drain(std::span<CanFrame> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && receive(out[n], 0) == IoStatus::kOk) ++n;
  return n;
}

void SimBus::advance(std::int64_t dt_ns) noexcept {
  if (dt_ns <= 0) return;
  const std::int64_t target = now_ns_ + dt_ns;
  const std::int64_t step = plant_->step_ns();
  const double dt_s = static_cast<double>(step) * 1e-9;
  // The plant clock runs in whole steps; now_ns_ may sit between two of them.
  while (plant_->time_ns() + step <= target) {
    plant_->step();
    const std::int64_t t = plant_->time_ns();
    now_ns_ = t;
    CanFrame f;
    if (plc_.update(t, f)) enqueue(f);
    plant_->set_duty(plc_.applied_duty());  // a watchdog trip acts from this instant
    for (int i = 0; i < kSensors; ++i)
      if (sensors_[i].update(t, dt_s, plant_->specific_force(i), plant_->static_specific_force(i), f)) {
        enqueue(f);
        // A gyro-aided sensor's Angular Rate Information, right behind its SSI2 frame.
        if (sensors_[i].rate_frame(f)) enqueue(f);
      }
    if (truth_cb_ && t >= next_truth_ns_) {
      next_truth_ns_ += truth_period_ns_;
      truth_cb_(truth());
    }
  }
  now_ns_ = target;
}

Truth SimBus::truth() const noexcept {
  Truth t = plant_->truth();
  t.time_ns = now_ns_;
  t.plc_state = static_cast<std::uint8_t>(plc_.state());
  return t;
}

void SimBus::set_truth_callback(std::function<void(const Truth&)> cb, std::int64_t period_ns) {
  truth_cb_ = std::move(cb);
  truth_period_ns_ = std::max<std::int64_t>(period_ns, plant_->step_ns());
  next_truth_ns_ = now_ns_;
}

void SimBus::set_sensor_fault(int sensor, SensorFault fault) noexcept {
  if (sensor >= 0 && sensor < kSensors) sensors_[sensor].set_fault(fault);
}

void SimBus::add_sensor_jump(int sensor, double jump_rad) noexcept {
  if (sensor >= 0 && sensor < kSensors) sensors_[sensor].add_jump(jump_rad);
}

void SimBus::set_drop_probability(FrameDirection dir, double p) noexcept {
  drop_p_[static_cast<std::size_t>(dir)] = std::clamp(p, 0.0, 1.0);
}

void SimBus::set_corrupt_probability(FrameDirection dir, double p) noexcept {
  corrupt_p_[static_cast<std::size_t>(dir)] = std::clamp(p, 0.0, 1.0);
}

void SimBus::set_bus_off(bool off) noexcept {
  bus_state_ = off ? exc::can::BusState::kBusOff : exc::can::BusState::kActive;
  if (off) {
    stats_.rx_dropped += size_;
    size_ = 0;
  }
}

void register_sim_bus() {
  exc::can::register_bus("sim", "sim[:PLANT.yaml]",
                         [](std::string_view plant, std::span<const std::uint32_t> /*rx_ids: all delivered*/,
                            const exc::can::BusOptions& o) -> std::unique_ptr<exc::can::CanBus> {
                           return std::make_unique<SimBus>(
                               plant.empty() ? default_plant_path() : std::string(plant), o.seed);
                         });
}

}  // namespace exc::sim
