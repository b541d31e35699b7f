// sensor_dynamics: the boom inclinometer's dynamic error against the true angle of its site, at a
// full-duty boom start, a full-duty reversal and a stop (with the bounce after it), and the
// daemon's joint-velocity estimate while moving, for three sensor models of the plant file:
//   fused   MEMS accelerometer + gyro in the sensor (the plant's default, docs/SENSORS.md),
//   plain   accelerometer only (`model: accelerometer`, dynamic_compensation 0: the hard case),
//   before  the first plant's model (`model: accelerometer`, dynamic_compensation 0.9), beside
//           the figures reported for it (docs/SENSORS.md).
// The plant is driven open-loop by the bench's own PLC frames (SimBus API only); the velocity
// figures come from the daemon's ControlLoop on the same schedule as `exc-bench estimator`.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::bench {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Variant {
  const char* name;
  const char* label;
  sim::InclinometerModel model;
  double dynamic_compensation;
};

constexpr std::array<Variant, 3> kVariants{{
    {"fused", "fused accelerometer + gyro (default)", sim::InclinometerModel::kFused, 0.9},
    {"plain", "plain accelerometer (no gyro)", sim::InclinometerModel::kAccelerometer, 0.0},
    {"before", "the earlier sensor model (accelerometer, compensation 0.9)",
     sim::InclinometerModel::kAccelerometer, 0.9},
}};

// Schedule of the open-loop boom test [s]. The up and down phases stay clear of the boom's stroke
// ends (an end-stop impact is not a sensor figure).
constexpr double kStart = 1.0;    // boom up at full duty
constexpr double kReverse = 2.0;  // full duty down
constexpr double kStop = 3.0;     // neutral
constexpr double kEnd = 7.0;

struct BoomFigures {
  double start_wrong_way_rad = 0.0;     // largest move against the motion before the reading follows
  double start_max_error_rad = 0.0;     // max |error| in the first 0.5 s of the start
  double reversal_max_error_rad = 0.0;  // max |error| in the 0.7 s after the reversal
  double stop_max_error_rad = 0.0;      // max |error| from the stop to the end
  double bounce_ratio = 0.0;            // peak-to-peak after the coast: sensor / truth
  double bounce_true_p2p_rad = 0.0;
  double still_error_rad = 0.0;  // mean error over the last 1 s (drift, zero duty)
};

class BoomRun {
 public:
  BoomRun(const sim::PlantConfig& plant, std::uint64_t seed) : sim_(plant, seed) {
    const sim::SensorConfig& s = plant.sensors[sim::kBoomSensor];
    address_ = s.address;
    axis_roll_ = s.axis == sim::SensorAxis::kRoll;
    sign_ = s.sign;
    bias_ = s.bias_rad;
    delay_ns_ = static_cast<std::int64_t>(std::llround(plant.inclinometer.can_delay_s * 1e9));
  }

  BoomFigures run(Trace& tr, const std::string& prefix) {
    command(0.0, false);
    step_ms(10);
    command(0.0, true);
    step_ms(10);
    if (sim_.plc().state() != can::PlcState::kEnabled)
      throw std::runtime_error("sensor_dynamics: the PLC did not enable");
    const double t0 = now_s();
    std::vector<double> t, meas, truth_at_sample, truth_rate;
    while (now_s() - t0 < kEnd) {
      const double u = now_s() - t0;
      const double duty = u < kStart ? 0.0 : (u < kReverse ? 1.0 : (u < kStop ? -1.0 : 0.0));
      command(duty, true);
      for (int ms = 0; ms < 10; ++ms) {
        step_ms(1);
        truth_ms_.push_back(true_phi());
        rate_ms_.push_back(sim_.truth().omega_rad_s[0]);
        std::array<can::CanFrame, 64> rx{};
        const std::size_t n = sim_.drain(rx);
        for (std::size_t i = 0; i < n; ++i) {
          can::SlopeReading r;
          if (can::decode_ssi2(rx[i], r) != can::DecodeStatus::kOk || r.source != address_) continue;
          // Compare with the truth when the sensor sampled (arrival minus the CAN delay): what
          // remains is the sensor's own error, filters included.
          const double ts = static_cast<double>(rx[i].timestamp_ns - delay_ns_) * 1e-9 - t0;
          const auto k = static_cast<long>(std::lround(ts * 1000.0)) - 1;
          if (k < 0 || k >= static_cast<long>(truth_ms_.size())) continue;
          t.push_back(ts);
          meas.push_back(sign_ * (axis_roll_ ? r.roll_rad : r.pitch_rad) - bias_);
          truth_at_sample.push_back(truth_ms_[static_cast<std::size_t>(k)]);
          truth_rate.push_back(rate_ms_[static_cast<std::size_t>(k)]);
        }
      }
    }
    BoomFigures f;
    const std::size_t n = t.size();
    double start_ref = 0.0;
    int final_n = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = meas[i] - truth_at_sample[i];
      if (t[i] < kStart) start_ref = meas[i];
      if (t[i] >= kStart && t[i] < kStart + 0.5) {
        f.start_max_error_rad = std::max(f.start_max_error_rad, std::abs(e));
        // Boom up: the true angle rises; a reading below its value at the start is the wrong way.
        f.start_wrong_way_rad = std::max(f.start_wrong_way_rad, start_ref - meas[i]);
      }
      if (t[i] >= kReverse && t[i] < kReverse + 0.7)
        f.reversal_max_error_rad = std::max(f.reversal_max_error_rad, std::abs(e));
      if (t[i] >= kStop) f.stop_max_error_rad = std::max(f.stop_max_error_rad, std::abs(e));
      if (t[i] >= kEnd - 1.0) {
        f.still_error_rad += e;
        ++final_n;
      }
    }
    f.still_error_rad /= std::max(1, final_n);
    // The bounce: from the end of the coast (the true rate's first zero crossing after the stop)
    // for 2 s, peak-to-peak of the sensor's in-plane angle and of the truth.
    std::size_t coast_end = n;
    for (std::size_t i = 1; i < n; ++i) {
      if (t[i] < kStop) continue;
      if (truth_rate[i] >= 0.0) {  // the boom was going down (rate < 0): the coast ends here
        coast_end = i;
        break;
      }
    }
    double smin = 1e9, smax = -1e9, tmin = 1e9, tmax = -1e9;
    for (std::size_t i = coast_end; i < n && t[i] < t[coast_end] + 2.0; ++i) {
      smin = std::min(smin, meas[i]);
      smax = std::max(smax, meas[i]);
      tmin = std::min(tmin, truth_at_sample[i]);
      tmax = std::max(tmax, truth_at_sample[i]);
    }
    if (coast_end < n) {
      f.bounce_true_p2p_rad = tmax - tmin;
      f.bounce_ratio = (smax - smin) / std::max(tmax - tmin, 1e-6);
    }
    tr.column("t_s") = t;
    tr.column(prefix + "_measured_rad") = meas;
    tr.column(prefix + "_true_rad") = truth_at_sample;
    return f;
  }

 private:
  void command(double boom_duty, bool enable) {
    can::PlcCommand c;
    c.duty[0] = static_cast<std::int16_t>(std::lround(boom_duty * can::kDutyMax));
    c.counter = counter_;
    counter_ = static_cast<std::uint8_t>((counter_ + 1) & 0x0F);
    c.enable = enable;
    (void)sim_.send(can::encode_plc_command(c));
  }
  void step_ms(int ms) { sim_.advance(static_cast<std::int64_t>(ms) * kSubstepNs); }
  double now_s() const { return static_cast<double>(sim_.now_ns()) * 1e-9; }
  /// The true in-plane angle of the boom sensor's site (its orientation to gravity).
  double true_phi() const {
    const std::array<double, 3> g = sim_.plant().static_specific_force(sim::kBoomSensor);
    return std::atan2(g[0], g[2]);
  }

  sim::SimBus sim_;
  std::uint8_t address_ = 0;
  bool axis_roll_ = false;
  int sign_ = 1;
  double bias_ = 0.0;
  std::int64_t delay_ns_ = 0;
  std::uint8_t counter_ = 0;
  std::vector<double> truth_ms_, rate_ms_;
};

/// The daemon's velocity estimate while moving, on the schedule of `exc-bench estimator`.
std::array<double, 3> omega_rms_error(const sim::PlantConfig& plant, const core::MachineConfig& machine,
                                      std::uint64_t seed, std::array<double, 3>& true_rms,
                                      std::int64_t& frames_unknown, std::int64_t& rate_unexpected) {
  LockstepRig rig(plant, machine, seed);
  if (!rig.engage()) throw std::runtime_error("sensor_dynamics: the daemon did not engage joint teleop");
  constexpr double kStill = 2.0, kSeg = 6.0;
  const double two_pi = 2.0 * std::numbers::pi;
  const int cycles = static_cast<int>(std::lround((kStill + 4 * kSeg) * 100.0));
  std::array<std::vector<double>, 3> err, tru;
  for (int i = 0; i < cycles; ++i) {
    const double t = static_cast<double>(i) * 0.01;
    std::array<double, 3> axes{0, 0, 0};
    if (t >= kStill) {
      const double u = t - kStill;
      const int seg = std::min(3, static_cast<int>(u / kSeg));
      const double s = u - seg * kSeg;
      const std::array<double, 3> amp{0.5, 0.5, 0.6};
      const std::array<double, 3> period{3.0, 2.0, 1.5};
      for (int j = 0; j < 3; ++j)
        if (seg == j || seg == 3)
          axes[static_cast<std::size_t>(j)] = amp[j] * std::sin(two_pi * s / period[j]);
    }
    rig.commands.teleop(axes, true);
    rig.cycle();
    if (t < kStill) continue;
    const core::EstimatedState& e = rig.loop.estimate();
    const sim::Truth truth = rig.sim.truth();
    for (std::size_t j = 0; j < 3; ++j) {
      err[j].push_back(e.omega[static_cast<Eigen::Index>(j)] - truth.omega_rad_s[j]);
      tru[j].push_back(truth.omega_rad_s[j]);
    }
  }
  frames_unknown = static_cast<std::int64_t>(rig.loop.counts().frames_unknown);
  rate_unexpected = 0;
  for (const std::uint64_t n : rig.loop.sensors().counts().rate_unexpected)
    rate_unexpected += static_cast<std::int64_t>(n);
  std::array<double, 3> out{};
  for (std::size_t j = 0; j < 3; ++j) {
    out[j] = rms(err[j]);
    true_rms[j] = rms(tru[j]);
  }
  return out;
}

std::string deg(double rad, int digits = 2) {
  return fmt(rad / kDeg, digits);
}

}  // namespace

Result run_sensor_dynamics(const Options& o) {
  Result r;
  r.title = "Inclinometer dynamics: fused vs plain accelerometer";
  const core::MachineConfig machine = core::load_machine_config(o.machine_file);
  Trace tr;
  tr.name = "sensor_dynamics";
  tr.attributes = {{"angle_unit", "rad"}, {"time_unit", "s"}};

  Table boom;
  boom.header = {"boom sensor",
                 "start: wrong way [deg]",
                 "start: max error [deg]",
                 "reversal: max error [deg]",
                 "stop: max error [deg]",
                 "bounce amplitude ratio",
                 "standstill error after [deg]"};
  Table vel;
  vel.header = {"velocity estimate while moving", "boom RMS error [rad/s]", "stick RMS error [rad/s]",
                "bucket RMS error [rad/s]"};
  std::array<double, 3> true_rms{};
  for (const Variant& v : kVariants) {
    sim::PlantConfig plant = plant_without_soil(o.plant_file);
    plant.inclinometer.model = v.model;
    plant.inclinometer.dynamic_compensation = v.dynamic_compensation;
    plant.inclinometer.rate_frame = false;
    BoomRun run(plant, o.seed);
    Trace one;
    const BoomFigures f = run.run(one, v.name);
    for (auto& [name, col] : one.columns) {
      if (name == "t_s" && !tr.columns.empty()) continue;
      tr.column(name) = col;
    }
    const std::string n = v.name;
    r.metric(n + "_boom_start_wrong_way_rad", f.start_wrong_way_rad);
    r.metric(n + "_boom_start_max_error_rad", f.start_max_error_rad);
    r.metric(n + "_boom_reversal_max_error_rad", f.reversal_max_error_rad);
    r.metric(n + "_boom_stop_max_error_rad", f.stop_max_error_rad);
    r.metric(n + "_boom_bounce_amplitude_ratio", f.bounce_ratio);
    r.metric(n + "_boom_standstill_error_rad", f.still_error_rad);
    boom.rows.push_back({v.label, deg(f.start_wrong_way_rad), deg(f.start_max_error_rad),
                         deg(f.reversal_max_error_rad), deg(f.stop_max_error_rad), fmt(f.bounce_ratio, 2),
                         deg(f.still_error_rad, 3)});
    // The estimator run uses the plant with its soil (as `exc-bench estimator` does).
    // The fused sensors also send their rate frames here (it changes no reading: the frame uses
    // no randomness), while the machine file says they send none (rate_frame: false): the daemon
    // must stay engaged, count them as unexpected and feed none of them (`exc-bench estimator`
    // measures them fed, with the machine file saying so).
    sim::PlantConfig with_soil = sim::load_plant(o.plant_file);
    with_soil.inclinometer = plant.inclinometer;
    with_soil.inclinometer.rate_frame = v.model == sim::InclinometerModel::kFused;
    std::int64_t unknown = 0, unexpected = 0;
    core::MachineConfig angles_only = machine;
    for (core::SensorMapping& m : angles_only.sensors.sensor) m.rate_frame = false;
    const std::array<double, 3> w =
        omega_rms_error(with_soil, angles_only, o.seed, true_rms, unknown, unexpected);
    if (with_soil.inclinometer.rate_frame) {
      r.metric("fused_daemon_frames_unknown_with_rate_frames", static_cast<double>(unknown));
      r.metric("fused_daemon_rate_frames_unexpected", static_cast<double>(unexpected));
      r.notes.push_back(
          "With the fused sensors sending ARI (PGN 61482) during the velocity run and the machine file "
          "saying they send none (`rate_frame: false`), the daemon stayed engaged; it counted " +
          std::to_string(unexpected) +
          " rate frames as unexpected (`rate_unexpected`, from its own sensors' addresses: ignored, never "
          "fed to the estimate) and " +
          std::to_string(unknown) +
          " frames as not its own (`frames_unknown`). `exc-bench estimator` measures the estimate with "
          "the rates fed (the machine file saying `rate_frame: true`).");
    }
    r.metric(n + "_boom_omega_rms_error_rad_s", w[0]);
    r.metric(n + "_stick_omega_rms_error_rad_s", w[1]);
    r.metric(n + "_bucket_omega_rms_error_rad_s", w[2]);
    vel.rows.push_back({v.label, fmt(w[0], 3), fmt(w[1], 3), fmt(w[2], 3)});
  }
  boom.rows.push_back({"reported for the earlier model", "1.3 - 3.8", "", "~10", "", "3.2 - 3.8", ""});
  vel.rows.push_back({"reported for the earlier model", "0.12", "0.08", "0.26"});
  vel.rows.push_back(
      {"true RMS rate (this run)", fmt(true_rms[0], 3), fmt(true_rms[1], 3), fmt(true_rms[2], 3)});
  r.paper_value("before_boom_start_wrong_way_min_rad", 1.3 * kDeg);
  r.paper_value("before_boom_start_wrong_way_max_rad", 3.8 * kDeg);
  r.paper_value("before_boom_reversal_max_error_rad", 10.0 * kDeg);
  r.paper_value("before_boom_bounce_amplitude_ratio_min", 3.2);
  r.paper_value("before_boom_bounce_amplitude_ratio_max", 3.8);
  r.paper_value("before_boom_omega_rms_error_rad_s", 0.12);
  r.paper_value("before_stick_omega_rms_error_rad_s", 0.08);
  r.paper_value("before_bucket_omega_rms_error_rad_s", 0.26);
  r.tables.push_back(boom);
  r.tables.push_back(vel);
  r.traces.push_back(tr);
  r.summary =
      "Open loop (the bench's own PLC frames, soil off): 1 s still, boom up at full duty for 1 s, full "
      "duty down for 1 s (the reversal), neutral for 4 s (the stop and its bounce). The boom inclinometer's "
      "in-plane reading (its bias removed) is compared with the true angle of its site when it sampled "
      "(frame arrival minus the CAN delay), so filter lag counts as error. Wrong way: how far the reading "
      "first drops below its value at the start while the boom rises. Bounce amplitude ratio: peak-to-peak "
      "of the reading over peak-to-peak of the truth, in the 2 s after the coast ends (the true rate's first "
      "zero crossing after the stop). Velocity: the daemon's estimate (`loop.estimate().omega`) against the "
      "true joint rates on the `exc-bench estimator` schedule (joint teleop, soil on), RMS over the moving "
      "phases. The same plant and seed for every sensor model; only `inclinometer.model` and "
      "`dynamic_compensation` change. Sensor model and parameters: docs/SENSORS.md.";
  r.notes.push_back(
      "The fused sensor's remaining error: accelerations that keep |f| near g (centripetal at speed, slow "
      "ones) leak in below its crossover; the rest is its output filter's lag. The plain accelerometer reads "
      "every acceleration of its site as tilt, through its 10 Hz filter only: the hard case a controller "
      "must "
      "survive. The first figures were measured from outside on an earlier plant (its boom rang more); the "
      "`before` row reproduces that sensor model on today's plant.");
  return r;
}

}  // namespace exc::bench
