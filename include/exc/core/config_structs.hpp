// Settings structs shared by the machine file (exc/core/machine_config.hpp) and the code that
// uses them (exc/control/limits.hpp, supervisor.hpp, exc/core/estimator.hpp): one struct per
// concept, each default defined once, here. The machine file's values override these defaults;
// the consumers' own config structs take their defaults from these, never from a second literal.
//
// Units: SI (rad, rad/s, m, s) as the member names say. Plain values, safe in the 100 Hz loop.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "exc/core/arm_model.hpp"

namespace exc::core {

/// Box the bucket tip must stay in, in S0 [m] (soft limits enforced in every mode).
struct WorkspaceLimits {
  double z_min_m = -6.0;  ///< depth floor: lowest tip height [m]
  double z_max_m = 7.0;   ///< ceiling: highest tip height [m]
  double x_min_m = 1.5;   ///< near virtual wall (towards the cab) [m]
  double x_max_m = 10.5;  ///< far virtual wall [m]
};

/// The job site's e-fence in the arm plane (what commercial systems call it): a depth floor, a
/// height ceiling and two virtual walls, kept by the bucket tip AND the stick end (the stick/bucket
/// pin, Eq. (2)) in every mode. It narrows the machine's workspace box for one site (a trench
/// floor, a ceiling under a power line, a wall near a road); the limits stage slows the arm on the
/// approach (band_m) and stops it at the fence (exc/control/limits.hpp). Machine file
/// `limits.efence:` (optional; absent = off).
struct EfenceConfig {
  bool enabled = false;           ///< the section is present and `enabled: true`
  double depth_floor_m = -4.0;    ///< lowest z of tip and stick end in S0 [m]
  double height_ceiling_m = 5.0;  ///< highest z [m]
  double near_wall_m = 2.0;       ///< smallest x (towards the cab) [m]
  double far_wall_m = 9.5;        ///< largest x [m]
  double band_m = 0.3;            ///< slow-down band inside each fence [m]
  /// The limiter keeps each fence this far inside [m] (`stop_margin_m`, optional): what the pose
  /// estimate's error and the plant's ringing leave after the stopping distance is accounted for
  /// (test/daemon/efence_test.cpp measures the overrun on the plant's truth; docs/SAFETY.md).
  double stop_margin_m = 0.12;
  /// Deceleration of a fence's point once the valves have closed [m/s^2] (`deceleration_m_s2`,
  /// optional): the v^2 / 2a part of the stopping distance.
  double deceleration_m_s2 = 6.0;
};

struct LimitsConfig {
  JointLimits joints;                              ///< soft joint limits, theta convention [rad]
  Eigen::Vector3d max_speed_rad_s{0.8, 1.0, 2.0};  ///< max |omega| per joint [rad/s]
  WorkspaceLimits workspace;                       ///< tip box in S0
  EfenceConfig efence;                             ///< site fence on tip and stick end (off by default)
  /// The soft joint limits' stop model (limits.joints.<joint>.stop_margin_deg and
  /// deceleration_rad_s2, optional), as the e-fence's: each joint is stopped this far inside its
  /// soft limits [rad], and once its valve has closed it decelerates at this rate [rad/s^2] (the
  /// w^2 / 2 alpha part of its stopping distance; exc/control/limits.hpp, docs/SAFETY.md).
  Eigen::Vector3d joint_stop_margin_rad{0.017453292519943295, 0.017453292519943295,
                                        0.017453292519943295};  ///< 1 deg
  Eigen::Vector3d joint_deceleration_rad_s2{3.0, 8.0, 12.0};
};

struct SafetyConfig {
  double sensor_stale_periods = 2.5;          ///< a sensor is stale after this many periods without a frame
  double max_sensor_rate_rad_s = 4.0;         ///< larger joint rates are implausible [rad/s]; the
                                              ///< sensor on link k may see k+1 times it
  double max_jump_rad = 0.15009831567151236;  ///< larger steps between two frames are implausible
                                              ///< [rad] (YAML max_jump_deg, default 8.6 deg)
  double frozen_time_s = 0.5;                 ///< unchanged reading this long while commanded to move [s]
  /// An accelerometer-only inclinometer (sensors.<s>.model: accelerometer) reads its site's
  /// acceleration as tilt: while any joint is commanded to move, and this long after, an
  /// implausible step or rate of it is a misreading as long as it lasts at most this long and the
  /// reading then lands where the link can have turned to; beyond, a fault (docs/SAFETY.md) [s].
  double misreading_time_s = 1.0;
  double teleop_timeout_s = 0.2;  ///< teleop command older than this (local receive time) -> stop [s]
  /// Retired: read so that machine files that carry it still load; no rule uses it (late cycles
  /// are counted, not faulted; the loop faults on the PLC's command deadline, PlcConfig::watchdog_s).
  int consecutive_overruns_fault = 2;
};

struct PlcConfig {
  std::uint8_t source_address = 0x21;  ///< the PLC's J1939 source address (status frames), 0..253
  std::uint8_t daemon_address = 0x27;  ///< our source address on command frames, 0..253
  double command_period_s = 0.01;      ///< period of the PLC command frame [s]
  double status_timeout_s = 0.1;       ///< no PLC status for this long -> fault [s]
  /// The PLC's command watchdog: it neutralises the valves when no command frame arrives for this
  /// long; the loop faults (kOverrun) when its commands are further apart than this [s].
  double watchdog_s = 0.05;
};

}  // namespace exc::core
