// Lower bounds on exc-bench's headline figures: what no causal controller on the identified plant
// can beat, computed from the machine file commissioning wrote (velocity_estimate.valves: dead
// time, spool lag, dead-zone edge and its spread; the joint model's speeds; the loop and sensor
// periods) and from the experiment's reference. docs/CONTROL.md "Bounds" derives each; a figure
// with no honest bound has none here (the caller reports NaN and says why).
//
// Units: SI (s, rad, rad/s, m). Bench code: allocates freely, never runs in the daemon's loop.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "exc/core/arm_model.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::bench {

/// One valve direction as the bounds see it.
struct ValveBound {
  /// Command frame -> the joint's true motion [s]: the identified dead time (command frame ->
  /// motion seen in the inclinometers) less the sensing share (sensing_share_s).
  double control_delay_s = 0.0;
  double observed_delay_s = 0.0;  ///< the identified dead time itself [s]
  double lag_s = 0.0;             ///< spool first-order time constant [s]
  double max_speed_rad_s = 0.0;   ///< |speed| at full opening, the fastest posture of the fit [rad/s]
  /// The joint model's v_n over the opening x in [0, 1] past the dead zone, normalised to 1 at
  /// full opening (speed = max_speed * shape(x)); sampled at 65 points.
  std::array<double, 65> shape{};
  /// |speed| the edge's unknown part leaves: the speed at half the identified edge spread
  /// (deadzone_span / 2) past the edge, the fastest posture [rad/s].
  double edge_speed_rad_s = 0.0;
};

/// A joint: both directions.
struct JointBound {
  ValveBound positive, negative;
  /// The machine file's valve timing was measured (provenance.valves not nominal): the bounds
  /// that rest on it are NaN otherwise (a template's dead time bounds nothing about this plant).
  bool identified = true;
};

/// Whether commissioning (or a hand override, named so in the file) set the valve timing.
[[nodiscard]] bool valve_timing_identified(const core::MachineConfig& m);

/// A bound as a table shows it: 4 decimals, or 2 significant digits below 0.001; "none" for NaN.
[[nodiscard]] std::string fmt_bound(double v);
/// figure / bound as a table shows it ("n/a" unless both finite and the bound positive).
[[nodiscard]] std::string fmt_ratio(double figure, double bound);

/// The part of an identified dead time that is sensing, not valve: the slowest inclinometer's
/// period twice (a sample is up to one period old when the loop reads it; the sensor's output
/// filter and the bus add up to as much again) plus one loop period [s]. An overestimate keeps
/// the bounds below what the plant allows.
[[nodiscard]] double sensing_share_s(const core::MachineConfig& m);

/// The bound model of joint `joint` (0 boom, 1 stick, 2 bucket) from a machine file.
[[nodiscard]] JointBound joint_bound(const core::MachineConfig& m, int joint);

/// Mean |omega - omega_d| [rad/s] no causal controller gets below on a demand it does not know in
/// advance. `demand[k]` is the demand of cycle k (applied at t = k period), judged against the
/// speed at (k+1) period, as exp_velocity.cpp samples it; the joint rests (demand 0) before. At
/// each change the joint is best off at the old demand (the new one could have gone either way),
/// keeps it for the control delay, then opens or closes its spool at the lag's full rate (target
/// saturated at full opening) until the new demand's opening is reached. With `predictable`, only
/// the first change is unknown (a smooth reference is predicted from its past after it starts):
/// the demand's start costs its dead time, the rest nothing. NaN when !joint.identified.
[[nodiscard]] double velocity_tracking_bound(const std::vector<double>& demand, double period_s,
                                             const JointBound& joint, bool predictable = false);

/// |tip| [m] per unit joint rate of each joint at theta: |d tip / d theta_j| [m/rad].
[[nodiscard]] std::array<double, 3> tip_levers(const core::ArmParameters& arm,
                                               const core::JointVector& theta);

/// Max tip error [m] no controller avoids on a path known in advance that starts joint j (moving[j])
/// from rest at `theta`: the edge's unknown part (deadzone_span) opens the valve at a speed off by
/// at least edge_speed, and nothing corrects it before the motion has been seen and a new command
/// has passed the valve (the identified dead time, command -> inclinometers). Largest over the
/// moving joints of lever * edge_speed * observed_delay (the smaller direction's). NaN when the
/// valve timing was not identified.
[[nodiscard]] double previewed_start_bound(const core::MachineConfig& m, const core::JointVector& theta,
                                           const std::array<bool, 3>& moving);

/// Mean distance [m] of the tip to a polygon walked by an operator at `speed_m_s` (corners not
/// announced): at each of `corners` turns the tip runs on in the old direction for the shortest
/// control delay of any joint, the distance growing at speed_m_s; that growth integrated over the
/// delay, divided by the run's length (`samples` cycles of period_s). NaN when the valve timing
/// was not identified.
[[nodiscard]] double unannounced_corner_bound(const core::MachineConfig& m, double speed_m_s, int corners,
                                              double period_s, int samples);

/// The joints' fastest speed in each direction [rad/s]: the full opening's (joint_bound) within
/// the soft speed limit (limits.max_speed_rad_s, the product's rule on every machine).
[[nodiscard]] std::array<std::array<double, 2>, 3> joint_speed_limits(const core::MachineConfig& m);

/// Time [s] a joint path (samples of theta in order) takes at best: each step at the speed of the
/// joint that needs longest for it, at its joint_speed_limits (index 0 rising, 1 falling).
[[nodiscard]] double stroke_time_bound(const std::vector<core::JointVector>& path,
                                       const std::array<std::array<double, 2>, 3>& speed);

}  // namespace exc::bench
