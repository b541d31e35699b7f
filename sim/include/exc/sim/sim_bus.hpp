// SimBus: the simulated excavator as a CanBus (bus URL `sim[:PLANT.yaml]`, registered with
// exc_can's bus registry by register_sim_bus()), stepped in lock-step with its user. It is its own
// TimeSource (own_time()): the daemon's loop runner reads now_ns() and calls advance(period) once
// per cycle, with the period of the machine file.
//
//   send()     delivers a frame to the PLC emulator at now_ns() (plc_emulator.hpp).
//   receive(), drain()
//              return the frames of the inclinometers (SSI2, 100 Hz each, own phase, CAN delay)
//              and the PLC status (20 ms) whose simulated arrival time <= now_ns(), oldest
//              first; CanFrame::timestamp_ns is that arrival time. A receive() timeout never
//              moves simulated time (only advance() does): with nothing due it returns kTimeout.
//   advance()  steps the plant (MuJoCo step, 1 ms by default) until now_ns() has moved by dt.
//
// Deterministic for a given plant and seed. send(), receive(), drain(), advance(), truth() and
// the fault setters never allocate or throw (ring buffers are preallocated; the truth callback
// is a std::function set up front). Construction allocates and throws (bad plant file:
// PlantConfigError; MuJoCo failure: std::runtime_error). One thread at a time: paced in real time,
// excavatord gives it a thread of its own behind the bus (daemon::PlantThreadBus), and the truth
// callback then runs on that thread.
//
// Ground truth (truth(), true_arm_parameters()) is for benchmarks and tests only: controllers
// must read only the CAN frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "exc/can/can_bus.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/sim/inclinometer.hpp"
#include "exc/sim/plant.hpp"
#include "exc/sim/plant_config.hpp"
#include "exc/sim/plc_emulator.hpp"
#include "exc/sim/rng.hpp"

namespace exc::sim {

/// Which way an injected frame fault acts.
enum class FrameDirection : std::uint8_t {
  kToDaemon = 0,  ///< sensor and PLC status frames
  kToPlc = 1,     ///< command frames from the daemon
};

class SimBus final : public exc::can::CanBus, public exc::can::TimeSource {
 public:
  /// Loads `plant_file` (see plant_config.hpp) and builds the plant.
  SimBus(const std::string& plant_file, std::uint64_t seed);
  SimBus(PlantConfig plant, std::uint64_t seed);
  ~SimBus() override;

  exc::can::IoStatus send(const exc::can::CanFrame& frame) noexcept override;
  exc::can::IoStatus receive(exc::can::CanFrame& frame, std::int64_t timeout_ns) noexcept override;
  std::size_t drain(std::span<exc::can::CanFrame> out) noexcept override;
  [[nodiscard]] exc::can::BusStats stats() const noexcept override { return stats_; }
  [[nodiscard]] exc::can::BusState state() const noexcept override { return bus_state_; }

  /// Steps the plant by dt_ns (>= 0) of simulated time.
  void advance(std::int64_t dt_ns) noexcept override;
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_ns_; }
  /// The simulator carries its own time.
  [[nodiscard]] exc::can::TimeSource* own_time() noexcept override { return this; }

  /// Ground truth now (benchmarks and tests only).
  [[nodiscard]] Truth truth() const noexcept;
  /// The true arm parameters in the convention of exc/core/arm_model.hpp (see Plant).
  [[nodiscard]] exc::core::ArmParameters true_arm_parameters() const noexcept {
    return plant_->true_arm_parameters();
  }
  /// True joint limits (cylinder stroke ends), theta convention.
  [[nodiscard]] exc::core::JointLimits true_joint_limits() const noexcept { return plant_->joint_limits(); }

  /// Called from advance() every `period_ns` of simulated time with the truth (the hook for
  /// EXC_SIM_TRUTH publishing and CSV logs). Set it before the loop starts; it must not block.
  void set_truth_callback(std::function<void(const Truth&)> cb, std::int64_t period_ns = 10'000'000);

  // ---- fault injection (tests) -------------------------------------------------------------
  void set_sensor_fault(int sensor, SensorFault fault) noexcept;
  /// Adds a step of jump_rad to one sensor's arm-plane angle from now on.
  void add_sensor_jump(int sensor, double jump_rad) noexcept;
  /// Probability [0, 1] that a frame in `dir` is silently lost.
  void set_drop_probability(FrameDirection dir, double p) noexcept;
  /// Probability [0, 1] that a frame in `dir` gets one random data bit flipped.
  void set_corrupt_probability(FrameDirection dir, double p) noexcept;
  /// Bus-off: nothing is delivered either way, send() returns kError, state() is kBusOff.
  void set_bus_off(bool off) noexcept;
  void set_plc_estop(bool pressed) noexcept { plc_.set_estop(pressed); }
  void set_operator_lever(bool moving) noexcept { plc_.set_operator_lever(moving); }
  void set_key_on(bool on) noexcept { plc_.set_key_on(on); }

  /// Puts the arm at rest at theta (tests, sweeps); the PLC keeps its state.
  void set_pose(const std::array<double, kJoints>& theta_rad) noexcept;

  [[nodiscard]] const Plant& plant() const noexcept { return *plant_; }
  [[nodiscard]] const PlcEmulator& plc() const noexcept { return plc_; }

 private:
  static constexpr std::size_t kQueueCapacity = 1024;

  void enqueue(exc::can::CanFrame f) noexcept;
  bool apply_faults(FrameDirection dir, exc::can::CanFrame& f) noexcept;
  void reset_sensors() noexcept;

  std::unique_ptr<Plant> plant_;
  PlcEmulator plc_;
  std::array<Inclinometer, kSensors> sensors_;
  Rng fault_rng_;
  std::array<double, 2> drop_p_{};
  std::array<double, 2> corrupt_p_{};
  exc::can::BusState bus_state_ = exc::can::BusState::kActive;
  exc::can::BusStats stats_{};
  std::int64_t now_ns_ = 0;
  // Receive queue, ordered by arrival time: a ring of kQueueCapacity frames.
  std::array<exc::can::CanFrame, kQueueCapacity> queue_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::function<void(const Truth&)> truth_cb_;
  std::int64_t truth_period_ns_ = 10'000'000;
  std::int64_t next_truth_ns_ = 0;
};

/// Registers the `sim[:PLANT.yaml]` scheme with exc::can::open_bus(): the plant file from the
/// URL (default_plant_path() when none), the seed from BusOptions::seed. Called once at start-up
/// by the programs that offer the simulator (explicitly: see exc/can/bus_registry.hpp for why).
void register_sim_bus();

}  // namespace exc::sim
