// The plant file's schema: every key once, in file order, with its unit, range and comment; the
// config engine (exc/core/config_schema.hpp) reads, checks, writes and compares with it.
#include "exc/sim/plant_config.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include "exc/sim/linkage.hpp"

namespace exc::sim {

namespace {

namespace cfg = core::config;
using cfg::closed;
using cfg::kDegrees;
using cfg::kMetres;
using cfg::kMilliseconds;
using cfg::kOptional;
using cfg::kSeconds;
using cfg::Reporter;
using cfg::TextRule;
using cfg::Unit;

constexpr std::array<const char*, kJoints> kJointNames{"boom", "stick", "bucket"};
constexpr std::array<const char*, kSensors> kSensorNames{"boom", "stick", "bucket", "cab"};
constexpr std::array<cfg::Choice<SensorAxis>, 2> kAxisChoices{
    {{"pitch", SensorAxis::kPitch}, {"roll", SensorAxis::kRoll}}};

constexpr Unit kKg{"kg"};
constexpr Unit kKgM2{"kg m^2"};
constexpr Unit kM3{"m^3"};
constexpr Unit kM3PerS{"m^3/s"};
constexpr Unit kNewton{"N"};
constexpr Unit kNsPerM{"N s/m"};
constexpr Unit kLeak{"m^3/(s Pa)"};
constexpr Unit kPa{"Pa"};
constexpr Unit kWatt{"W"};
constexpr Unit kHz{"Hz"};
constexpr Unit kMPerS{"m/s"};
constexpr Unit kNPerM{"N/m"};
constexpr Unit kNsPerM2{"N s/m^2"};
constexpr Unit kFraction{"duty fraction"};
constexpr long double kDegL = cfg::kPiL / 180.0L;
constexpr Unit kDegPerS{"deg/s", kDegL};
constexpr Unit kDegPerHour{"deg/h", kDegL / 3600.0L};
constexpr Unit kDegPerRtHour{"deg/sqrt(h)", kDegL / 60.0L};  // deg/sqrt(h) = deg/60/sqrt(s)
constexpr Unit kMicroGPerRtHz{"ug/sqrt(Hz)", 9.80665e-6L};
constexpr std::array<cfg::Choice<InclinometerModel>, 2> kInclinometerModels{
    {{"fused", InclinometerModel::kFused}, {"accelerometer", InclinometerModel::kAccelerometer}}};
constexpr std::array<cfg::Choice<bool>, 2> kBooleans{{{"true", true}, {"false", false}}};
constexpr std::array<cfg::Choice<SoilModel>, 3> kSoilModels{
    {{"none", SoilModel::kNone}, {"tip", SoilModel::kTip}, {"earthmoving", SoilModel::kEarthmoving}}};
constexpr std::array<cfg::Choice<SoilMaterial>, 4> kSoilMaterials{
    {{"other", SoilMaterial::kOther},
     {"loam", SoilMaterial::kLoam},
     {"stiff_clay", SoilMaterial::kStiffClay},
     {"sand_gravel", SoilMaterial::kSandGravel}}};
constexpr Unit kNPerM3{"N/m^3"};

template <class V>
void vec2(V& v, const char* key, Vec2& x, double lim, const char* doc, cfg::Need need = cfg::kRequired) {
  v.list(key, std::array<double*, 2>{&x.x, &x.z}, closed(-lim, lim, kMetres), doc, need);
}

template <class V>
void describe_plant(V& v, PlantConfig& c) {
  v.section("plant", "which machine this is", [&] {
    v.text("name", c.name, TextRule::kNonEmpty, "short plant id");
    v.text("description", c.description, TextRule::kAny, "free text", kOptional);
  });
  v.section("geometry", "pins and links (frames: exc/sim/plant_config.hpp)", [&] {
    GeometryConfig& g = c.geometry;
    vec2(v, "boom_foot_world_m", g.boom_foot_world_m, 20.0, "C, from the swing axis on the ground");
    v.real("boom_length_m", g.boom_length_m, closed(0.5, 20.0, kMetres), "C -> F, the true l1");
    v.real("stick_length_m", g.stick_length_m, closed(0.3, 10.0, kMetres), "F -> G, the true l2");
    vec2(v, "boom_cylinder_base_m", g.boom_cyl_base_m, 10.0, "A, relative to C, chassis frame");
    vec2(v, "boom_cylinder_rod_m", g.boom_cyl_rod_m, 10.0, "B, boom frame");
    vec2(v, "stick_cylinder_base_m", g.stick_cyl_base_m, 10.0, "D, boom frame");
    vec2(v, "stick_cylinder_rod_m", g.stick_cyl_rod_m, 10.0, "E, stick frame");
    vec2(v, "bucket_cylinder_base_m", g.bucket_cyl_base_m, 10.0, "I, stick frame");
    vec2(v, "rocker_pivot_m", g.rocker_pivot_m, 10.0, "K, stick frame");
    v.real("rocker_length_m", g.rocker_length_m, closed(0.05, 3.0, kMetres), "K -> J");
    v.real("coupler_length_m", g.coupler_length_m, closed(0.05, 3.0, kMetres), "J -> L");
    v.real("bucket_link_radius_m", g.bucket_link_radius_m, closed(0.05, 3.0, kMetres), "G -> L");
    v.real("bucket_link_angle_deg", g.bucket_link_angle_rad, closed(-180.0, 180.0, kDegrees),
           "G -> L direction in the bucket frame");
    v.real("bucket_tip_radius_m", g.bucket_tip_radius_m, closed(0.1, 5.0, kMetres), "G -> tip");
    v.real("bucket_bottom_deg", g.bucket_bottom_rad, closed(-180.0, 180.0, kDegrees),
           "pin->tip line to bucket floor (reported, not simulated)", kOptional);
  });
  v.section("links", "com in the link frame, inertia about the com (pin axis)", [&] {
    for (int j = 0; j < kJoints; ++j) {
      LinkConfig& l = c.links[static_cast<std::size_t>(j)];
      v.section(kJointNames[static_cast<std::size_t>(j)], nullptr, [&] {
        v.real("mass_kg", l.mass_kg, closed(1.0, 1e5, kKg), "link mass");
        vec2(v, "com_m", l.com_m, 20.0, "centre of mass, link frame");
        v.real("inertia_kgm2", l.inertia_kgm2, closed(0.1, 1e7, kKgM2), "about the pin axis through the com");
      });
    }
  });
  v.section("cylinders", "bore, rod diameter; pin-to-pin lengths; totals over parallel cylinders", [&] {
    for (int j = 0; j < kJoints; ++j) {
      CylinderConfig& y = c.cylinders[static_cast<std::size_t>(j)];
      v.section(kJointNames[static_cast<std::size_t>(j)], nullptr, [&] {
        v.real("bore_m", y.bore_m, closed(0.01, 1.0, kMetres), "piston diameter");
        v.real("rod_m", y.rod_m, closed(0.005, 1.0, kMetres), "rod diameter");
        v.real("length_min_m", y.length_min_m, closed(0.1, 10.0, kMetres), "pin to pin, fully retracted");
        v.real("length_max_m", y.length_max_m, closed(0.1, 10.0, kMetres), "pin to pin, fully extended");
        v.integer("count", y.count, 1, 4, "cylinders acting in parallel", kOptional);
        v.real("dead_volume_m3", y.dead_volume_m3, closed(1e-5, 0.1, kM3), "hose + valve volume per chamber",
               kOptional);
        v.real("coulomb_friction_n", y.coulomb_friction_n, closed(0.0, 1e6, kNewton), "seal friction",
               kOptional);
        v.real("viscous_friction_ns_m", y.viscous_friction_ns_m, closed(0.0, 1e7, kNsPerM),
               "viscous friction", kOptional);
        v.real("leakage_m3_s_pa", y.leakage_m3_s_pa, closed(0.0, 1e-9, kLeak), "piston leakage A <-> B",
               kOptional);
        // Seal friction with breakaway, pressure-dependent level, smooth zero crossing (docs/PLANT.md).
        v.real("stribeck_ratio", y.stribeck_ratio, closed(1.0, 3.0), "breakaway / Coulomb friction",
               kOptional);
        v.real("stribeck_velocity_m_s", y.stribeck_velocity_m_s, closed(1e-4, 0.1, kMPerS),
               "breakaway excess decays over this speed", kOptional);
        v.real("seal_pressure_friction_m", y.seal_pressure_friction_m, closed(0.0, 2e-3, kMetres),
               "friction x seal contact width (N per Pa per m of seal)", kOptional);
        v.real("friction_smoothing_m_s", y.friction_smoothing_m_s, closed(1e-3, 0.05, kMPerS),
               "width of the smooth zero crossing", kOptional);
      });
    }
  });
  v.section("valves", "deadzone_pos/neg: duty fraction where the spool opens", [&] {
    for (int j = 0; j < kJoints; ++j) {
      ValveConfig& x = c.valves[static_cast<std::size_t>(j)];
      v.section(kJointNames[static_cast<std::size_t>(j)], nullptr, [&] {
        v.real("deadzone_pos", x.deadzone_pos, closed(0.0, 0.6, kFraction), "spool opens, positive duty");
        v.real("deadzone_neg", x.deadzone_neg, closed(0.0, 0.6, kFraction), "spool opens, negative duty");
        v.real("hysteresis", x.hysteresis, closed(0.0, 0.2, kFraction), "pilot play", kOptional);
        v.real("spool_tau_s", x.spool_tau_s, closed(0.005, 1.0, kSeconds), "main spool first-order lag");
        // The dead-time ring holds 64 steps of the finest allowed timestep; 60 ms is plenty.
        v.real("dead_time_s", x.dead_time_s, closed(0.0, 0.06, kSeconds), "main spool dead time");
        v.real("flow_extend_m3_s", x.flow_extend_m3_s, closed(1e-5, 0.05, kM3PerS),
               "meter-in flow, full spool, extending");
        v.real("flow_retract_m3_s", x.flow_retract_m3_s, closed(1e-5, 0.05, kM3PerS), "same, retracting");
        v.real("meter_out_dp_extend_pa", x.meter_out_dp_extend_pa, closed(1e4, 3e7, kPa),
               "meter-out pressure drop at full extend flow", kOptional);
        v.real("meter_out_dp_retract_pa", x.meter_out_dp_retract_pa, closed(1e4, 3e7, kPa),
               "same, retracting (large = load-holding notch)", kOptional);
        v.real("opening_exponent", x.opening_exponent, closed(0.5, 3.0), "area ~ spool^n", kOptional);
        // Closed-spool leakage and retract regeneration (docs/PLANT.md).
        v.real("centre_leakage_m3_s_pa", x.centre_leakage_m3_s_pa, closed(0.0, 1e-11, kLeak),
               "laminar leakage across each overlapped land", kOptional);
        v.real("regeneration", x.regeneration, closed(0.0, 2.0),
               "A -> B check-valve area relative to the A -> T notch (0 = none)", kOptional);
      });
    }
  });
  v.section("hydraulics", "pump and circuit", [&] {
    HydraulicConfig& h = c.hydraulics;
    v.real("pump_flow_max_m3_s", h.pump_flow_max_m3_s, closed(1e-4, 0.1, kM3PerS), "pump flow limit");
    v.real("pump_power_w", h.pump_power_w, closed(1e3, 2e6, kWatt), "hydraulic power the engine can give");
    v.real("pump_efficiency", h.pump_efficiency, closed(0.3, 1.0), "fraction", kOptional);
    v.real("standby_pressure_pa", h.standby_pressure_pa, closed(0.0, 5e6, kPa), "pump standby", kOptional);
    v.real("relief_pressure_pa", h.relief_pressure_pa, closed(5e6, 6e7, kPa), "main relief");
    v.real("ls_margin_pa", h.ls_margin_pa, closed(5e5, 5e6, kPa), "load-sensing compensator margin");
    v.real("bulk_modulus_pa", h.bulk_modulus_pa, closed(1e8, 2e9, kPa), "effective (oil + hoses)", kOptional);
    v.real("tank_pressure_pa", h.tank_pressure_pa, closed(0.0, 1e6, kPa), "return line", kOptional);
    // Aerated oil and line losses (docs/PLANT.md).
    v.real("air_fraction", h.air_fraction, closed(0.0, 0.1), "entrained air at 1 bar, volume fraction",
           kOptional);
    v.real("line_loss_pa", h.line_loss_pa, closed(0.0, 5e6, kPa), "work-port line drop at its largest flow",
           kOptional);
    // Port valves of the valve block: make-up checks, port reliefs, their seat leakage (docs/PLANT.md).
    v.real("port_relief_ratio", h.port_relief_ratio, closed(1.0, 1.3),
           "port relief cracking / main relief (5-10 % above)", kOptional);
    v.real("port_relief_override", h.port_relief_override, closed(0.01, 0.5),
           "port relief rise above cracking at rated flow, fraction of cracking", kOptional);
    v.real("makeup_cracking_pa", h.makeup_cracking_pa, closed(0.0, 0.2e6, kPa),
           "make-up check opens this far below the return line", kOptional);
    v.real("makeup_dp_pa", h.makeup_dp_pa, closed(1e4, 1e6, kPa), "open make-up check's drop at rated flow",
           kOptional);
    v.real("port_valve_leakage_m3_s_pa", h.port_valve_leakage_m3_s_pa, closed(0.0, 1e-11, kLeak),
           "seat leakage of each port's relief + make-up, port -> tank", kOptional);
    // Hose-wall viscoelasticity and the pump's response (docs/PLANT.md).
    v.real("hose_viscoelastic_fraction", h.hose_viscoelastic_fraction, closed(0.0, 0.5),
           "share of a chamber's compliance that lags the pressure (hose walls)", kOptional);
    v.real("hose_relaxation_s", h.hose_relaxation_s, closed(0.005, 1.0, kSeconds),
           "relaxation time of the hose walls' delayed compliance", kOptional);
    v.real("pump_response_s", h.pump_response_s, closed(0.0, 0.5, kSeconds),
           "first-order lag of the pump pressure's rise", kOptional);
  });
  v.section("sensors", "alpha_deg is alpha_i of Eq. (1) (exc/core/arm_model.hpp)", [&] {
    for (int i = 0; i < kSensors; ++i) {
      SensorConfig& x = c.sensors[static_cast<std::size_t>(i)];
      v.section(kSensorNames[static_cast<std::size_t>(i)], nullptr, [&] {
        v.address("address", x.address, "J1939 source address, 0..253 (0xE2 or 226)");
        v.choice("axis", x.axis, kAxisChoices, "pitch | roll: the SSI2 axis carrying the arm-plane angle");
        v.sign("sign", x.sign, "+1 | -1: reading(axis) = sign * phi_i");
        v.real("alpha_deg", x.alpha_rad, closed(-45.0, 45.0, kDegrees), "mounting offset alpha_i");
        vec2(v, "position_m", x.position_m, 20.0, "site on its link (cab: chassis, world frame)");
        v.real("bias_deg", x.bias_rad, closed(-2.0, 2.0, kDegrees), "constant output bias", kOptional);
        v.real("other_axis_deg", x.other_axis_rad, closed(-10.0, 10.0, kDegrees),
               "out-of-plane axis (side tilt)", kOptional);
        v.real("phase_ms", x.phase_s, closed(0.0, 9.999, kMilliseconds), "first sample time", kOptional);
      });
    }
  });
  v.section(
      "inclinometer", "sensor model",
      [&] {
        InclinometerConfig& n = c.inclinometer;
        v.real("rate_hz", n.rate_hz, closed(10.0, 100.0, kHz), "output rate", kOptional);
        v.real("lpf_hz", n.lpf_hz, closed(0.5, 100.0, kHz), "first-order low-pass on specific force",
               kOptional);
        v.real("noise_deg", n.noise_rad, closed(0.0, 1.0, kDegrees), "white noise RMS on each angle",
               kOptional);
        v.real("quant_deg", n.quant_rad, closed(0.0, 1.0, kDegrees), "output resolution", kOptional);
        v.real("can_delay_ms", n.can_delay_s, closed(0.0, 50.0, kMilliseconds), "sample -> bus", kOptional);
        v.real("dynamic_compensation", n.dynamic_compensation, closed(0.0, 1.0),
               "model accelerometer only: share of the a/g error a stand-in fusion removes", kOptional);
        // The gyro-aided (fused) dynamic inclinometer (docs/SENSORS.md).
        v.choice("model", n.model, kInclinometerModels, "fused (MEMS accelerometer + gyro) or accelerometer",
                 kOptional);
        v.real("crossover_hz", n.crossover_hz, closed(0.005, 5.0, kHz),
               "complementary filter: accelerometer below, gyro above", kOptional);
        v.real("output_lpf_hz", n.output_lpf_hz, closed(0.5, 200.0, kHz), "the sensor's own output filter",
               kOptional);
        v.real("accel_noise_ug_rthz", n.accel_noise_mps2_rthz, closed(0.0, 5000.0, kMicroGPerRtHz),
               "accelerometer noise density", kOptional);
        v.real("gyro_arw_deg_rth", n.gyro_arw_rad_rts, closed(0.0, 10.0, kDegPerRtHour),
               "gyro angle random walk", kOptional);
        v.real("gyro_bias_deg_s", n.gyro_bias_rad_s, closed(0.0, 5.0, kDegPerS), "turn-on gyro bias RMS",
               kOptional);
        v.real("gyro_bias_instability_deg_h", n.gyro_bias_instability_rad_s, closed(0.0, 360.0, kDegPerHour),
               "in-run gyro bias instability", kOptional);
        v.real("gyro_bias_tau_s", n.gyro_bias_tau_s, closed(1.0, 1e5, kSeconds),
               "correlation time of the bias instability", kOptional);
        v.real("bias_estimator_tau_s", n.bias_estimator_tau_s, closed(1.0, 1e4, kSeconds),
               "the sensor's slow gyro-bias estimator", kOptional);
        v.real("accel_reject_g", n.accel_reject_g, closed(0.0, 1.0),
               "accelerometer weight falls to 0 at this | |f| - g | [g]", kOptional);
        v.real("innovation_limit_deg", n.innovation_limit_rad, closed(0.1, 180.0, kDegrees),
               "largest accelerometer correction per sample", kOptional);
        v.real("bias_update_max_rate_deg_s", n.bias_update_max_rate_rad_s, closed(0.0, 100.0, kDegPerS),
               "bias learning only below this gyro rate", kOptional);
        v.choice("rate_frame", n.rate_frame, kBooleans, "also send Angular Rate Information (PGN 61482)",
                 kOptional);
      },
      kOptional);
  v.section(
      "soil", "soil model",
      [&] {
        SoilConfig& s = c.soil;
        v.choice("model", s.model, kSoilModels,
                 "none | tip (force at the tip only) | earthmoving (cut surface, bucket load; docs/SOIL.md)",
                 kOptional);
        v.choice("material", s.material, kSoilMaterials,
                 "other | loam | stiff_clay | sand_gravel: the class the parameters describe (a label)",
                 kOptional);
        v.real("surface_z_m", s.surface_z_m, closed(-10.0, 10.0, kMetres),
               "flat soil surface height in world", kOptional);
        v.real("x_min_m", s.x_min_m, closed(0.0, 30.0, kMetres), "soil starts this far in front of C",
               kOptional);
        // The earthmoving model (docs/SOIL.md: equations, sources of the defaults).
        v.real("length_m", s.length_m, closed(0.5, 100.0, kMetres), "profile length from x_min_m", kOptional);
        v.real("resolution_m", s.resolution_m, closed(0.005, 0.1, kMetres), "profile cell width", kOptional);
        v.integer("profile_points", s.profile_points, 0, kSoilProfilePoints,
                  "0: flat at surface_z_m; 2..8: piecewise linear through the first N points (S0)",
                  kOptional);
        auto& px = s.profile_x_m;
        auto& pz = s.profile_z_m;
        v.list("profile_x_m",
               std::array<double*, kSoilProfilePoints>{&px[0], &px[1], &px[2], &px[3], &px[4], &px[5], &px[6],
                                                       &px[7]},
               closed(-50.0, 100.0, kMetres), "breakpoint x in S0 (increasing)", kOptional);
        v.list("profile_z_m",
               std::array<double*, kSoilProfilePoints>{&pz[0], &pz[1], &pz[2], &pz[3], &pz[4], &pz[5], &pz[6],
                                                       &pz[7]},
               closed(-20.0, 20.0, kMetres), "breakpoint z in S0", kOptional);
        v.real("unit_weight_n_m3", s.unit_weight_n_m3, closed(5e3, 3e4, kNPerM3), "gamma, bank unit weight",
               kOptional);
        v.real("cohesion_pa", s.cohesion_pa, closed(0.0, 5e5, kPa), "c", kOptional);
        v.real("friction_angle_deg", s.friction_angle_rad, closed(0.5, 50.0, kDegrees),
               "phi, internal friction", kOptional);
        v.real("tool_friction_deg", s.tool_friction_rad, closed(0.0, 45.0, kDegrees),
               "delta, soil-steel friction", kOptional);
        v.real("adhesion_pa", s.adhesion_pa, closed(0.0, 5e5, kPa), "c_a, soil-steel adhesion", kOptional);
        v.real("surcharge_pa", s.surcharge_pa, closed(0.0, 1e6, kPa), "q, load on the surface ahead",
               kOptional);
        v.real("swell_factor", s.swell_factor, closed(1.0, 2.0), "loose / bank volume", kOptional);
        v.real("repose_angle_deg", s.repose_angle_rad, closed(10.0, 60.0, kDegrees), "loose material at rest",
               kOptional);
        v.real("rake_min_deg", s.rake_min_rad, closed(1.0, 45.0, kDegrees),
               "rake angle clamp [this, 100 deg]", kOptional);
        v.real("edge_thickness_m", s.edge_thickness_m, closed(0.0, 0.3, kMetres), "bearing width of the edge",
               kOptional);
        v.real("body_modulus_n_m3", s.body_modulus_n_m3, closed(0.0, 1e9, kNPerM3),
               "subgrade modulus under the bucket's floor and back", kOptional);
        v.real("rest_speed_m_s", s.rest_speed_m_s, closed(0.01, 1.0, kMPerS), "resistance onset speed v0",
               kOptional);
        v.real("bucket_width_m", s.bucket_width_m, closed(0.1, 5.0, kMetres), "cutting width", kOptional);
        v.real("bucket_capacity_m3", s.bucket_capacity_m3, closed(0.01, 20.0, kM3),
               "heaped capacity (SAE J296)", kOptional);
        vec2(v, "load_com_m", s.load_com_m, 5.0, "load's centre of mass, bucket frame", kOptional);
        v.real("dump_begin_deg", s.dump_begin_rad, closed(-180.0, 360.0, kDegrees),
               "out of the ground, Theta below this starts the dump", kOptional);
        v.real("dump_end_deg", s.dump_end_rad, closed(-180.0, 360.0, kDegrees),
               "Theta where the bucket is empty", kOptional);
        // The original tip model (model: tip).
        v.real("cutting_n_per_m", s.cutting_n_per_m, closed(0.0, 1e8, kNPerM), "resistance per m of depth",
               kOptional);
        v.real("bearing_n_per_m", s.bearing_n_per_m, closed(0.0, 1e8, kNPerM), "upward force per m of depth",
               kOptional);
        v.real("damping_ns_per_m2", s.damping_ns_per_m2, closed(0.0, 1e8, kNsPerM2),
               "viscous, per m of depth", kOptional);
      },
      kOptional);
  v.section(
      "simulation", "integration and start pose",
      [&] {
        v.real("timestep_s", c.timestep_s, closed(1e-4, 2e-3, kSeconds), "MuJoCo step", kOptional);
        v.integer("hydraulic_substeps", c.hydraulic_substeps, 1, 32, "pressure steps per MuJoCo step",
                  kOptional);
        auto& t = c.initial_theta_rad;
        v.list("initial_theta_deg", std::array<double*, 3>{&t[0], &t[1], &t[2]},
               closed(-180.0, 360.0, kDegrees), "theta of arm_model.hpp", kOptional);
        v.integer("plc_watchdog_ms", c.plc_watchdog_ms, 10, 1000, "emulated PLC watchdog", kOptional);
        v.integer("plc_status_period_ms", c.plc_status_period_ms, 10, 1000, "PLC status frame period",
                  kOptional);
      },
      kOptional);
}

// ---- cross-field checks ------------------------------------------------------------------------

void check_cylinders(const PlantConfig& c, const Reporter& rep) {
  for (int j = 0; j < kJoints; ++j) {
    const CylinderConfig& y = c.cylinders[static_cast<std::size_t>(j)];
    const std::string w = std::string("cylinders.") + kJointNames[static_cast<std::size_t>(j)];
    if (!(y.rod_m < y.bore_m))
      rep.fail(w + ".rod_m", "must be smaller than bore_m (" + cfg::format_real(y.bore_m) + " m)");
    if (!(y.length_max_m > y.length_min_m + 0.05))
      rep.fail(w + ".length_max_m", "must exceed length_min_m by more than 0.05 m");
  }
}

void check_sensors(const PlantConfig& c, const Reporter& rep) {
  for (int i = 0; i < kSensors; ++i) {
    const std::string w = std::string("sensors.") + kSensorNames[static_cast<std::size_t>(i)];
    for (int k = 0; k < i; ++k) {
      if (c.sensors[static_cast<std::size_t>(i)].address == c.sensors[static_cast<std::size_t>(k)].address) {
        rep.fail(w + ".address",
                 "address " + cfg::format_hex(c.sensors[static_cast<std::size_t>(i)].address) +
                     " is already used by sensors." + kSensorNames[static_cast<std::size_t>(k)]);
      }
    }
  }
  if (c.sensors[kCabSensor].alpha_rad != 0.0)
    rep.fail("sensors.cab.alpha_deg", "must be 0: Eq. (1) has no cab mounting offset (use bias_deg)");
}

void check_inclinometer(const PlantConfig& c, const Reporter& rep) {
  const InclinometerConfig& n = c.inclinometer;
  if (n.rate_frame && n.model != InclinometerModel::kFused)
    rep.fail("inclinometer.rate_frame", "needs model: fused (an accelerometer-only sensor has no gyro)");
  // The sensor's internal loop runs at the plant step; its crossover must sit well below the
  // output rate or the filter is no filter.
  if (n.crossover_hz * 10.0 > n.rate_hz) rep.fail("inclinometer.crossover_hz", "must be <= rate_hz / 10");
  // The bias estimator must be much slower than the crossover (else the two loops interact).
  if (n.bias_estimator_tau_s * 2.0 * std::numbers::pi * n.crossover_hz < 3.0)
    rep.fail("inclinometer.bias_estimator_tau_s", "must be >= 3 / (2 pi crossover_hz)");
}

void check_soil(const PlantConfig& c, const Reporter& rep) {
  const SoilConfig& s = c.soil;
  if (s.profile_points == 1)
    rep.fail("soil.profile_points", "must be 0 (flat) or 2..8 (a line needs two points)");
  for (int k = 1; k < s.profile_points; ++k) {
    if (!(s.profile_x_m[static_cast<std::size_t>(k)] > s.profile_x_m[static_cast<std::size_t>(k - 1)] + 1e-3))
      rep.fail("soil.profile_x_m[" + std::to_string(k) + "]",
               "must exceed the point before by more than 1 mm (x increasing)");
  }
  if (!(s.length_m >= 4.0 * s.resolution_m)) rep.fail("soil.length_m", "must be at least 4 x resolution_m");
  if (!(s.dump_begin_rad > s.dump_end_rad + 1e-3))
    rep.fail("soil.dump_begin_deg", "must exceed dump_end_deg");
}

// A make-up check that opened only below 0 Pa gauge would never open before the oil cavitates.
void check_port_valves(const PlantConfig& c, const Reporter& rep) {
  const HydraulicConfig& h = c.hydraulics;
  if (h.makeup_cracking_pa > h.tank_pressure_pa)
    rep.fail("hydraulics.makeup_cracking_pa",
             "must not exceed tank_pressure_pa (" + cfg::format_real(h.tank_pressure_pa) + " Pa)");
}

void check_timestep(const PlantConfig& c, const Reporter& rep) {
  if (std::fmod(std::round(c.timestep_s * 1e9), 1e4) != 0.0)
    rep.fail("simulation.timestep_s", "must be a whole number of 10 microseconds");
}

// The linkage must close over the whole cylinder strokes, the initial pose must lie inside them.
void check_linkage(const PlantConfig& c, const Reporter& rep) {
  JointRanges ranges;
  std::string why;
  if (!compute_stroke_limits(c, ranges, why)) rep.fail("cylinders", "cylinder strokes: " + why);
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (int j = 0; j < kJoints; ++j) {
    const double q = theta_to_q(j, c.initial_theta_rad[static_cast<std::size_t>(j)]);
    const double lo =
        std::min(ranges.q_lower[static_cast<std::size_t>(j)], ranges.q_upper[static_cast<std::size_t>(j)]);
    const double hi =
        std::max(ranges.q_lower[static_cast<std::size_t>(j)], ranges.q_upper[static_cast<std::size_t>(j)]);
    if (q < lo || q > hi) {
      std::ostringstream os;
      os << "= " << c.initial_theta_rad[static_cast<std::size_t>(j)] / kDeg
         << " deg lies outside the stroke limits [" << q_to_theta(j, lo) / kDeg << ", "
         << q_to_theta(j, hi) / kDeg << "] (theta convention)";
      rep.fail("simulation.initial_theta_deg[" + std::to_string(j) + "]", os.str());
    }
  }
}

struct PlantSchema {
  using Value = PlantConfig;
  static constexpr const char* kKind = "plant file";
  static constexpr const char* kHeader =
      "# excavatord simulated plant (the TRUTH of one machine). Units are in the key names:\n"
      "# _m metres, _deg degrees, _s seconds, _ms milliseconds, _pa Pa, _m3_s m^3/s, _kg, _n N.\n"
      "# Frames: exc/sim/plant_config.hpp.\n";
  // Deepest valid path: root, links, boom, com_m list.
  static constexpr int kMaxDepth = 4;
  template <class V>
  static void describe(V& v, PlantConfig& c) {
    describe_plant(v, c);
  }
  static constexpr std::array<cfg::Check<PlantConfig>, 7> kChecks{{
      {"soil: profile points increasing, dump angles ordered", check_soil},
      {"cylinders: rod below bore, stroke > 5 cm", check_cylinders},
      {"inclinometer: rate frame needs a gyro, filter crossovers", check_inclinometer},
      {"sensors: one address each, no cab offset", check_sensors},
      {"simulation: timestep in 10 us steps", check_timestep},
      {"hydraulics: make-up checks open above 0 Pa", check_port_valves},
      {"linkage closes over the strokes, start pose inside", check_linkage},
  }};
  // A plant file is the simulated machine's truth, not a setting: whoever models a machine writes
  // it from published figures (docs/PLANT.md, docs/SENSORS.md, docs/SOIL.md); family:N plants are
  // generated from a seed (sim/src/plant_family.cpp).
  static constexpr std::array<cfg::Owner, 2> kOwners{{
      {"", "expert (plant modeller); family:N: the family generator"},
      {"simulation", "expert, or the caller (exc-sim, exc-bench flags)"},
  }};
};

std::string resolve(const std::string& name) {
  namespace fs = std::filesystem;
#ifdef EXC_SIM_SOURCE_PLANT_DIR
  const fs::path src = fs::path(EXC_SIM_SOURCE_PLANT_DIR) / (name + ".yaml");
  if (fs::exists(src)) return src.string();
#endif
#ifdef EXC_SIM_INSTALLED_PLANT_DIR
  return (fs::path(EXC_SIM_INSTALLED_PLANT_DIR) / (name + ".yaml")).string();
#else
  return name + ".yaml";
#endif
}

}  // namespace

std::string plant_config_reference() {
  return cfg::reference<PlantSchema>();
}

PlantConfig load_plant(const std::string& path) {
  PlantConfig c = cfg::load_file<PlantSchema>(path);
  c.source_file = path;
  return c;
}

PlantConfig load_plant_from_string(const std::string& yaml, const std::string& name_for_errors) {
  PlantConfig c = cfg::parse_text<PlantSchema>(yaml, name_for_errors);
  c.source_file = name_for_errors;
  return c;
}

void validate_plant(const PlantConfig& config) {
  cfg::validate<PlantSchema>(config);
}

std::string plant_to_yaml(const PlantConfig& config) {
  return cfg::to_yaml<PlantSchema>(config);
}

void save_plant(const PlantConfig& config, const std::string& path) {
  cfg::save_file<PlantSchema>(config, path);
}

std::string first_difference(const PlantConfig& a, const PlantConfig& b) {
  return cfg::first_difference<PlantSchema>(a, b);
}

std::string default_plant_path() {
  return resolve("ze205e");
}
std::string plant_path(const std::string& name) {
  return resolve(name);
}

}  // namespace exc::sim
