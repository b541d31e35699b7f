// The plant description: the TRUTH of one simulated excavator (sim/plants/*.yaml), kept apart
// from config/machines/*.yaml (what the daemon believes). Pin coordinates, link masses, cylinder
// sizes, hydraulic constants, hidden sensor mounting offsets, sensor noise, soil.
//
// Frames (all planar, in the arm plane; y of MuJoCo is the pin axis):
//   world  x forward, z up, origin on the ground below the swing axis.
//   S0     the arm frame of exc/core/arm_model.hpp: origin at the boom foot pin C, axes parallel
//          to world (the machine stands level).
//   link   each link frame has its origin at the link's proximal pin and x along the link line
//          of the simplified arm model (boom: C -> F, stick: F -> G, bucket: G -> tip); z is x
//          turned +90 deg (towards +z when the link is horizontal and points forward).
// Hinge angles of the MuJoCo model (q) relate to theta of arm_model.hpp as
//   q1 = theta_1, q2 = theta_2 - pi, q3 = -theta_3 (all counter-clockwise seen from the left).
//
// Units: the structs hold SI (m, kg, s, Pa, m^3/s, rad). Every YAML key carries its unit as a
// suffix, like the machine files: `_m`, `_kg`, `_kgm2`, `_m3`, `_n`, `_ns_m`, `_pa`, `_w`,
// `_m3_s`, `_s`, `_hz`; `_deg` keys are converted to radians and `_ms` keys to seconds on load.
// Keys without a suffix are dimensionless (duty fractions, counts, exponents, efficiency).
//
// File rules: the config engine's (exc/core/config_schema.hpp): unknown and duplicate keys,
// quoted numbers, non-integers where an integer is wanted, anchors, a second document ... are
// refused as `FILE:LINE:COL: key.path: rule`. Adding a key is one line in describe_plant().
//
// Loading allocates and throws PlantConfigError; nothing here is for the 100 Hz loop.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "exc/core/config_schema.hpp"

namespace exc::sim {

/// The three arm joints, in the order used by every array in exc_sim.
enum Joint : int { kBoom = 0, kStick = 1, kBucket = 2 };
/// The four inclinometers, in the order of phi_1..phi_4 of Eq. (1).
enum SensorIndex : int { kBoomSensor = 0, kStickSensor = 1, kBucketSensor = 2, kCabSensor = 3 };

inline constexpr int kJoints = 3;
inline constexpr int kSensors = 4;

/// A point or vector in a planar frame: (x, z) [m].
struct Vec2 {
  double x = 0.0;
  double z = 0.0;
};

struct GeometryConfig {
  Vec2 boom_foot_world_m{0.15, 2.0};     ///< boom foot pin C in world [m]
  double boom_length_m = 5.746;          ///< C -> F, the true l1 [m]
  double stick_length_m = 2.938;         ///< F -> G, the true l2 [m]
  Vec2 boom_cyl_base_m{0.10, -0.85};     ///< pin A, relative to C in the chassis (world) frame
  Vec2 boom_cyl_rod_m{2.50, -0.10};      ///< pin B, boom frame
  Vec2 stick_cyl_base_m{3.10, 1.00};     ///< pin D, boom frame
  Vec2 stick_cyl_rod_m{-0.85, 0.30};     ///< pin E, stick frame
  Vec2 bucket_cyl_base_m{0.35, 0.55};    ///< pin I, stick frame
  Vec2 rocker_pivot_m{2.425, 0.0};       ///< pin K, stick frame
  double rocker_length_m = 0.70;         ///< K -> J (J is the bucket cylinder rod pin)
  double coupler_length_m = 0.65;        ///< J -> L
  double bucket_link_radius_m = 0.50;    ///< G -> L
  double bucket_link_angle_rad = 1.745;  ///< direction of G -> L in the bucket frame [rad]
  double bucket_tip_radius_m = 1.47;     ///< G -> tip [m]
  double bucket_bottom_rad = 0.0;        ///< pin->tip line to bucket floor (reported, not simulated)
};

struct LinkConfig {
  double mass_kg = 1000.0;
  Vec2 com_m{1.0, 0.0};          ///< centre of mass, link frame [m]
  double inertia_kgm2 = 1000.0;  ///< about the pin axis through the centre of mass [kg m^2]
};

struct CylinderConfig {
  double bore_m = 0.12;
  double rod_m = 0.085;
  double length_min_m = 1.9;           ///< pin-to-pin length, fully retracted [m]
  double length_max_m = 3.2;           ///< pin-to-pin length, fully extended [m]
  int count = 1;                       ///< cylinders acting in parallel (the boom has two)
  double dead_volume_m3 = 2e-3;        ///< hose + valve volume per chamber (all cylinders) [m^3]
  double coulomb_friction_n = 3000.0;  ///< seal friction (all cylinders) [N]
  double viscous_friction_ns_m = 2e4;  ///< [N s/m]
  double leakage_m3_s_pa = 1e-13;      ///< piston leakage A <-> B [m^3/(s Pa)]
  // ---- seal friction (docs/PLANT.md) -------------------------------------------------------
  // F = [F_c(p) + (F_s - F_c(p)) exp(-(v/v_s)^2)] tanh(v/v_t) + b v, with the Coulomb level
  // F_c(p) = coulomb_friction + seal_pressure_friction * (|p_A - p_B| pi bore + p_B pi rod) * count:
  // the seal lips press harder on the bore and the rod the more pressure they seal.
  double stribeck_ratio = 1.4;             ///< breakaway / Coulomb friction F_s / F_c [-]
  double stribeck_velocity_m_s = 0.01;     ///< v_s: the breakaway excess decays over this speed [m/s]
  double seal_pressure_friction_m = 5e-4;  ///< mu x seal contact width [m] (N per Pa per m of seal)
  double friction_smoothing_m_s = 0.004;   ///< v_t of the smooth zero crossing [m/s]
  // ---- end of the damping terms -----------------------------------------------------------
};

struct ValveConfig {
  double deadzone_pos = 0.20;              ///< |duty| fraction where the spool starts to open, positive duty
  double deadzone_neg = 0.20;              ///< same for negative duty
  double hysteresis = 0.04;                ///< pilot hysteresis (play) as a duty fraction
  double spool_tau_s = 0.08;               ///< main spool first-order lag [s]
  double dead_time_s = 0.03;               ///< main spool dead time [s]
  double flow_extend_m3_s = 6e-3;          ///< compensated meter-in flow at full spool, extending
  double flow_retract_m3_s = 4e-3;         ///< same, retracting
  double meter_out_dp_extend_pa = 1.0e6;   ///< meter-out pressure drop at full extend flow
  double meter_out_dp_retract_pa = 1.0e6;  ///< same, retracting (large = load-holding notch)
  double opening_exponent = 1.3;           ///< area ~ spool^n: progressive metering notches
  // ---- closed-spool leakage and regeneration (docs/PLANT.md) --------------------------------
  /// Laminar leakage across each overlapped land, P -> A/B and A/B -> T (annular clearance
  /// flow, pi d c^3 / (12 mu L)): new valves about 1e-14, worn ones 1e-13 [m^3/(s Pa)].
  double centre_leakage_m3_s_pa = 1e-14;
  /// Regeneration on retract: area of the A -> B check-valve passage relative to the A -> T
  /// meter-out notch (0 = none). Boom-down regeneration lets the bore-side oil refill the rod
  /// side, so the boom lowers faster than the pump alone would allow.
  double regeneration = 0.0;
  // ---- end of the damping terms -----------------------------------------------------------
};

struct HydraulicConfig {
  double pump_flow_max_m3_s = 7.3e-3;
  double pump_power_w = 1.1e5;
  double pump_efficiency = 0.85;
  double standby_pressure_pa = 2.0e6;
  double relief_pressure_pa = 34.3e6;
  double ls_margin_pa = 2.5e6;     ///< load-sensing compensator margin
  double bulk_modulus_pa = 1.0e9;  ///< effective (oil + hoses)
  double tank_pressure_pa = 0.2e6;
  // ---- aerated oil and line losses (docs/PLANT.md) ------------------------------------------
  /// Entrained (undissolved) air at atmospheric pressure, volume fraction. With it the effective
  /// bulk modulus falls at low pressure: 1/beta(p) = 1/bulk_modulus + x(p) / (n p_abs),
  /// x(p) = air_fraction (p_atm / p_abs)^(1/n), n = 1.4 (adiabatic at these frequencies).
  double air_fraction = 0.002;
  /// Pressure drop of one work-port line (hose, pipes, valve passages; turbulent, ~Q^2) at the
  /// largest flow the line carries [Pa].
  double line_loss_pa = 0.6e6;
  // ---- end of the damping terms -----------------------------------------------------------
  // ---- the valve block's port valves (docs/PLANT.md "Make-up checks, port reliefs") ---------
  // Every work port (A and B of each section) has a make-up (anti-cavitation) check from the
  // return line and a port (secondary) relief to it; their poppet seats leak a little.
  /// Port relief cracking pressure / relief_pressure_pa: 5-10 % above the main relief, so the
  /// pump never opens it; only a load that drives the piston does (a stop, a blow) [-].
  double port_relief_ratio = 1.08;
  /// Pressure rise above cracking at which a port relief passes its port's rated flow, as a
  /// fraction of the cracking pressure (the override of a direct-acting relief) [-].
  double port_relief_override = 0.10;
  /// The make-up check opens once the chamber is this far below the return line [Pa].
  double makeup_cracking_pa = 0.03e6;
  /// Further drop across the open make-up check at the port's rated flow (linear) [Pa].
  double makeup_dp_pa = 0.1e6;
  /// Laminar seat leakage of each port's relief + make-up pair, port -> tank [m^3/(s Pa)]: poppet
  /// seats are leak-free when new (0); worn or contaminated seats leak (the family draws it).
  double port_valve_leakage_m3_s_pa = 0.0;
  // ---- what takes energy out of a stop and out of the start from standby (docs/PLANT.md) -----
  /// Share of each chamber's compliance (at high pressure) that lags the pressure: the hose
  /// walls' rubber creeps (viscoelastic) while the oil and steel respond at once. A standard
  /// linear solid: that share follows the pressure with `hose_relaxation_s`, the rest instantly;
  /// the static stiffness stays bulk_modulus_pa's. 0.3 (hose share of the compliance) x 0.4
  /// (delayed share of a rubber hose wall's) [-].
  double hose_viscoelastic_fraction = 0.12;
  /// Relaxation time of that delayed share [s]: its loss peaks near 1 / (2 pi tau), the arm's
  /// 2-5 Hz for 0.03-0.08 s.
  double hose_relaxation_s = 0.05;
  /// The variable pump's response (swash-plate upstroke and pump-line pressurisation): the pump
  /// pressure rises toward load + margin as a first-order lag of this time constant; it falls at
  /// once (destroking and the LS drain are fast). 0 = the pressure follows at once [s].
  double pump_response_s = 0.05;
};

enum class SensorAxis : std::uint8_t { kPitch = 0, kRoll = 1 };

struct SensorConfig {
  std::uint8_t address = 0xE2;           ///< J1939 source address
  SensorAxis axis = SensorAxis::kPitch;  ///< which SSI2 axis carries the arm-plane angle
  int sign = 1;                          ///< reading(axis) = sign * phi_i
  double alpha_rad = 0.0;                ///< mounting offset: exactly alpha_i of Eq. (1) in arm_model.hpp
  Vec2 position_m{1.0, 0.3};             ///< site on its link (cab: on the chassis, world frame)
  double bias_rad = 0.0;                 ///< constant output bias of the in-plane angle
  double other_axis_rad = 0.0;           ///< true value of the out-of-plane axis (side tilt)
  double phase_s = 0.0;                  ///< first sample time, sets its own 100 Hz phase
};

/// How the inclinometer turns what it senses into an angle (InclinometerConfig::model).
enum class InclinometerModel : std::uint8_t {
  kFused = 0,          ///< MEMS accelerometer + gyro, complementary filter (a dynamic inclinometer)
  kAccelerometer = 1,  ///< accelerometer only (static inclinometer; with dynamic_compensation)
};

struct InclinometerConfig {
  double rate_hz = 100.0;
  double lpf_hz = 10.0;        ///< first-order low-pass on specific force
  double noise_rad = 1.75e-4;  ///< white output noise RMS on each angle
  double quant_rad = 1.75e-4;  ///< output resolution
  double can_delay_s = 0.005;  ///< sample -> arrival on the bus
  /// model kAccelerometer only: fraction of the acceleration-induced angle error (about a/g rad)
  /// removed by a stand-in for gyro fusion: 0 = a plain accelerometer inclinometer, 0.9 the
  /// first "dynamic" sensor model (kept so its figures can be reproduced).
  double dynamic_compensation = 0.9;

  // ---- the gyro-aided (fused) dynamic inclinometer (docs/SENSORS.md) ---------------------------
  /// `model: fused` (MEMS accelerometer + gyro, complementary filter inside the sensor) or
  /// `model: accelerometer` (no gyro: specific force -> lpf_hz low-pass -> angle; the hard case).
  InclinometerModel model = InclinometerModel::kFused;
  double crossover_hz = 0.1;            ///< complementary-filter crossover: accelerometer below, gyro above
  double output_lpf_hz = 20.0;          ///< the sensor's own output filter (first order) on angle and rate
  double accel_noise_mps2_rthz = 6e-4;  ///< accelerometer noise density [m/s^2/sqrt(Hz)] (~60 ug/rtHz)
  double gyro_arw_rad_rts = 5.8e-5;     ///< gyro angle random walk [rad/sqrt(s)] (0.2 deg/sqrt(h))
  double gyro_bias_rad_s = 1.75e-3;     ///< turn-on bias RMS [rad/s] (0.1 deg/s), per axis, seeded
  double gyro_bias_instability_rad_s = 2.4e-5;  ///< in-run bias instability [rad/s] (5 deg/h)
  double gyro_bias_tau_s = 100.0;      ///< correlation time of the bias instability (Gauss-Markov) [s]
  double bias_estimator_tau_s = 30.0;  ///< time constant of the sensor's slow gyro-bias estimator [s]
  /// Acceleration rejection: the accelerometer's correction weight falls linearly from 1 to 0 as
  /// | |f| - g | grows from 0 to accel_reject_g * g (0 = always trust the accelerometer).
  double accel_reject_g = 0.1;
  /// Innovation limit: the accelerometer's correction (its angle minus the estimate) is clamped to
  /// +-this [rad], so a tilt reading far from the gyro's (an acceleration, not a tilt) pulls
  /// the estimate by at most 2 pi crossover * this per second.
  double innovation_limit_rad = 0.035;
  /// The bias estimator learns only while the gyro reads less than this (zero-motion update) [rad/s].
  double bias_update_max_rate_rad_s = 0.0175;
  /// Also send Angular Rate Information (PGN 61482) every sample (fused model only: it has a gyro).
  bool rate_frame = false;
  // ---- end of the fused inclinometer --------------------------------------------------------
};

/// Which soil the plant simulates (SoilConfig::model).
enum class SoilModel : std::uint8_t {
  kNone = 0,         ///< no soil: the arm moves in air
  kTip = 1,          ///< the original tip force (depth-proportional, nothing removed)
  kEarthmoving = 2,  ///< cut surface, bucket load, spoil (exc/sim/soil.hpp, docs/SOIL.md)
};

/// What the soil's parameters describe (SoilConfig::material): a label the benches judge figures by
/// (dig fill and cycle per soil); the model uses the parameters only. docs/SOIL.md gives the
/// family's parameters for each and their sources.
enum class SoilMaterial : std::uint8_t {
  kOther = 0,       ///< parameters set by hand, no class named
  kLoam = 1,        ///< medium (firm) clay loam: the ze205e default
  kStiffClay = 2,   ///< stiff clay: high cohesion and adhesion, low friction angle
  kSandGravel = 3,  ///< sand and gravel: no cohesion, dense, high friction angle
};

/// Most breakpoints of an initial profile (SoilConfig::profile_points).
inline constexpr int kSoilProfilePoints = 8;
inline constexpr double kSoilDeg = 3.14159265358979323846 / 180.0;

/// The soil (docs/SOIL.md for the model, the sources of the defaults and what is not modelled).
/// Defaults: a medium (firm) clay loam, the bucket of a 20 t machine.
struct SoilConfig {
  SoilModel model = SoilModel::kEarthmoving;
  SoilMaterial material = SoilMaterial::kOther;  ///< the class of soil described (a label)
  double surface_z_m = 0.0;  ///< flat initial surface height in world [m] (profile_points == 0)
  double x_min_m = 3.0;      ///< soil starts this far in front of C (S0 x) [m]
  // ---- the earthmoving model (docs/SOIL.md) ------------------------------------------------
  double length_m = 9.0;       ///< the profile runs from x_min_m over this length [m]
  double resolution_m = 0.02;  ///< cell width [m]
  /// Initial shape: 0 = flat at surface_z_m; 2..8 = piecewise linear through the first N points
  /// (S0 x, S0 z, x increasing), held flat beyond the first and last.
  int profile_points = 0;
  std::array<double, kSoilProfilePoints> profile_x_m{};
  std::array<double, kSoilProfilePoints> profile_z_m{};
  double unit_weight_n_m3 = 18.0e3;             ///< gamma, bank (in situ) unit weight [N/m^3]
  double cohesion_pa = 12.0e3;                  ///< c [Pa]
  double friction_angle_rad = 28.0 * kSoilDeg;  ///< phi, internal friction angle
  double tool_friction_rad = 18.0 * kSoilDeg;   ///< delta, soil-steel friction angle
  double adhesion_pa = 5.0e3;                   ///< c_a, soil-steel adhesion [Pa]
  double surcharge_pa = 0.0;                    ///< q, load on the surface in front of the blade [Pa]
  double swell_factor = 1.25;                   ///< loose volume / bank volume of the same mass [-]
  double repose_angle_rad = 35.0 * kSoilDeg;    ///< loose material's angle of repose
  double rake_min_rad = 10.0 * kSoilDeg;        ///< the rake angle used is clamped to [this, 100 deg]
  double edge_thickness_m = 0.04;  ///< bearing width of the edge when it is pushed straight in [m]
  /// Subgrade modulus under the bucket's floor and back (Winkler): pressure per m of the body's
  /// embedding below the surface, up to the bearing capacity (S11) [N/m^3].
  double body_modulus_n_m3 = 3.0e7;
  /// Below this edge speed the resistance is scaled by v / sqrt(v^2 + v0^2) (regularised
  /// Coulomb-like onset; keeps the explicit 1 ms force stable) [m/s].
  double rest_speed_m_s = 0.1;
  double bucket_width_m = 1.20;      ///< cutting width [m]
  double bucket_capacity_m3 = 1.00;  ///< heaped capacity (SAE J296 / ISO 7451), loose [m^3]
  Vec2 load_com_m{0.75, 0.25};       ///< centre of mass of the load, bucket frame [m]
  /// Out of the ground the bucket holds all it can while Theta >= dump_begin, nothing at
  /// dump_end, linearly between (Theta of docs/FRAMES.md) [rad].
  double dump_begin_rad = 90.0 * kSoilDeg;
  double dump_end_rad = 30.0 * kSoilDeg;
  // ---- the original tip model (model: tip) ---------------------------------------------
  double cutting_n_per_m = 2.0e5;    ///< resistance opposing tip motion, per m of depth [N/m]
  double bearing_n_per_m = 4.0e5;    ///< upward force per m of depth [N/m]
  double damping_ns_per_m2 = 2.0e5;  ///< viscous, per m of depth [N s/m^2]
};

struct PlantConfig {
  std::string name;
  std::string description;  ///< free text (plant.description)
  std::string source_file;  ///< where it was loaded from (for messages)
  GeometryConfig geometry;
  std::array<LinkConfig, kJoints> links{};
  std::array<CylinderConfig, kJoints> cylinders{};
  std::array<ValveConfig, kJoints> valves{};
  HydraulicConfig hydraulics;
  std::array<SensorConfig, kSensors> sensors{};
  InclinometerConfig inclinometer;
  SoilConfig soil;
  double timestep_s = 0.001;   ///< MuJoCo step
  int hydraulic_substeps = 4;  ///< pressure integration steps per MuJoCo step
  std::array<double, kJoints> initial_theta_rad{0.35, 1.75, 1.2};  ///< theta of arm_model.hpp
  std::uint16_t plc_watchdog_ms = 50;
  std::uint16_t plc_status_period_ms = 20;
};

/// A plant file that breaks a rule: the config engine's one error type. what() reads
/// `FILE:LINE:COL: key.path: rule` (1-based; `FILE: (no position): ...` without a position).
using PlantConfigError = core::ConfigError;

/// Loads and validates a plant file. Throws PlantConfigError (bad content) naming file, line,
/// column and rule; unknown keys are errors too (a typo must not silently fall back to a default).
[[nodiscard]] PlantConfig load_plant(const std::string& path);

/// The plant file's key reference (docs/CONFIG.md's table), from the schema itself.
[[nodiscard]] std::string plant_config_reference();
/// Same from YAML text; `name_for_errors` stands in for the file name in messages.
[[nodiscard]] PlantConfig load_plant_from_string(const std::string& yaml, const std::string& name_for_errors);
/// The per-key rules and cross-field checks of load_plant on an in-memory plant (no position).
void validate_plant(const PlantConfig& config);
/// The commented YAML save_plant writes (block style, every key, units in the keys).
[[nodiscard]] std::string plant_to_yaml(const PlantConfig& config);
/// Validates, then writes atomically like save_machine_config (FILE.tmp.XXXXXX, fsync, FILE.bak,
/// rename, fsync of the directory); load_plant of the result gives back `config` exactly
/// (except source_file). Throws PlantConfigError (invalid) or std::system_error (I/O).
void save_plant(const PlantConfig& config, const std::string& path);
/// Key path of the first field where a and b differ ("" when equal; source_file is ignored).
[[nodiscard]] std::string first_difference(const PlantConfig& a, const PlantConfig& b);

/// The ze205e plant: the source tree's sim/plants/ze205e.yaml when it exists, else the installed
/// ${datadir}/excavatord/plants/ze205e.yaml.
[[nodiscard]] std::string default_plant_path();
/// A named plant file ("ze205e", "xe75d") resolved like default_plant_path().
[[nodiscard]] std::string plant_path(const std::string& name);

}  // namespace exc::sim
