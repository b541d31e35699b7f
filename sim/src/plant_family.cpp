#include "exc/sim/plant_family.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "exc/sim/linkage.hpp"
#include "exc/sim/rng.hpp"

namespace exc::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRefMassKg = 25000.0;   // the ze205e the family is scaled from
constexpr double kHysteresisMax = 0.09;  // a worn pilot stage (new proportional pilots: 3-5 %)

class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * rng_.uniform(); }
  double factor(double spread) { return uniform(1.0 - spread, 1.0 + spread); }
  bool coin() { return rng_.uniform() < 0.5; }

 private:
  Rng rng_;
};

Vec2 scaled(Vec2 v, double s) {
  return {v.x * s, v.z * s};
}

// The 25 t reference every member is scaled from: the ze205e plant's values (sim/plants/ze205e.yaml),
// built in so that the family does not depend on where the plant files are installed.
PlantConfig reference_plant() {
  PlantConfig c;
  GeometryConfig& g = c.geometry;
  g.boom_foot_world_m = {0.15, 2.00};
  g.boom_length_m = 5.746;
  g.stick_length_m = 2.938;
  g.boom_cyl_base_m = {0.10, -0.85};
  g.boom_cyl_rod_m = {2.50, -0.10};
  g.stick_cyl_base_m = {3.10, 1.00};
  g.stick_cyl_rod_m = {-0.85, 0.30};
  g.bucket_cyl_base_m = {0.35, 0.55};
  g.rocker_pivot_m = {2.438, 0.0};
  g.rocker_length_m = 0.80;
  g.coupler_length_m = 0.75;
  g.bucket_link_radius_m = 0.50;
  g.bucket_link_angle_rad = 110.0 * kDeg;
  g.bucket_tip_radius_m = 1.47;
  g.bucket_bottom_rad = 35.0 * kDeg;
  c.links[kBoom] = {1500.0, {2.60, 0.30}, 4000.0};
  c.links[kStick] = {850.0, {0.90, 0.05}, 1000.0};
  c.links[kBucket] = {800.0, {0.65, 0.15}, 300.0};
  const std::array<std::array<double, 4>, kJoints> cyl{
      {{0.120, 0.085, 1.90, 3.23}, {0.140, 0.100, 2.10, 3.59}, {0.120, 0.085, 1.466, 2.716}}};
  const std::array<double, kJoints> dead{3.0e-3, 2.0e-3, 1.5e-3};
  const std::array<double, kJoints> coulomb{6000.0, 4000.0, 3000.0};
  const std::array<double, kJoints> viscous{1.0e5, 2.0e4, 1.5e4};
  for (int j = 0; j < kJoints; ++j) {
    CylinderConfig& y = c.cylinders[j];
    y.bore_m = cyl[j][0];
    y.rod_m = cyl[j][1];
    y.length_min_m = cyl[j][2];
    y.length_max_m = cyl[j][3];
    y.count = j == kBoom ? 2 : 1;
    y.dead_volume_m3 = dead[j];
    y.coulomb_friction_n = coulomb[j];
    y.viscous_friction_ns_m = viscous[j];
  }
  const std::array<std::array<double, 4>, kJoints> flow{
      {{8.0e-3, 6.5e-3, 1.0e6, 3.0e6}, {7.0e-3, 4.2e-3, 1.5e6, 1.5e6}, {4.5e-3, 3.1e-3, 1.0e6, 1.0e6}}};
  for (int j = 0; j < kJoints; ++j) {
    ValveConfig& v = c.valves[j];
    v.flow_extend_m3_s = flow[j][0];
    v.flow_retract_m3_s = flow[j][1];
    v.meter_out_dp_extend_pa = flow[j][2];
    v.meter_out_dp_retract_pa = flow[j][3];
  }
  c.valves[kBucket].meter_out_dp_retract_pa = 1.0e6;
  HydraulicConfig& h = c.hydraulics;
  h.pump_flow_max_m3_s = 8.0e-3;
  h.pump_power_w = 1.45e5;
  h.pump_efficiency = 0.9;
  h.relief_pressure_pa = 34.3e6;
  h.ls_margin_pa = 2.5e6;
  const std::array<Vec2, kSensors> pos{{{3.00, 0.45}, {1.00, 0.25}, {0.40, 0.35}, {-0.80, 0.60}}};
  for (int i = 0; i < kSensors; ++i) {
    c.sensors[i].address = static_cast<std::uint8_t>(0xE2 + i);
    c.sensors[i].position_m = pos[i];
  }
  c.initial_theta_rad = {20.0 * kDeg, 100.0 * kDeg, 60.0 * kDeg};
  return c;
}

// The scale factors of one member: s from the mass (the cube root: lengths of a machine of the same
// build), sb and ss the boom's and the stick's own proportions around it.
struct Scales {
  double s = 1.0, sb = 1.0, ss = 1.0;
};

// The linkage's lengths and pins, scaled from the reference with the member's proportions.
void draw_geometry(Draw& d, const PlantConfig& ref, const Scales& k, PlantConfig& c) {
  const double sb = k.sb, ss = k.ss;
  GeometryConfig& g = c.geometry;
  const GeometryConfig& r = ref.geometry;
  g.boom_foot_world_m = scaled(r.boom_foot_world_m, sb);
  g.boom_length_m = r.boom_length_m * sb;
  g.boom_cyl_base_m = scaled(r.boom_cyl_base_m, sb);
  g.boom_cyl_rod_m = scaled(r.boom_cyl_rod_m, sb);
  g.stick_cyl_base_m = scaled(r.stick_cyl_base_m, sb);
  g.stick_length_m = r.stick_length_m * ss;
  g.stick_cyl_rod_m = scaled(r.stick_cyl_rod_m, ss);
  g.bucket_cyl_base_m = scaled(r.bucket_cyl_base_m, ss);
  g.rocker_pivot_m = scaled(r.rocker_pivot_m, ss);
  g.rocker_length_m = r.rocker_length_m * ss;
  g.coupler_length_m = r.coupler_length_m * ss;
  g.bucket_link_radius_m = r.bucket_link_radius_m * ss;
  g.bucket_tip_radius_m = r.bucket_tip_radius_m * ss * d.factor(0.05);
  g.bucket_bottom_rad = r.bucket_bottom_rad + d.uniform(-5.0, 5.0) * kDeg;
}

// Cylinder strokes, bores and friction; false when the drawn linkage does not close at the range
// ends. The strokes are the pin-to-pin lengths at the reference's joint range ends, so the scaled
// linkage sweeps the same working range (as a designer would size them).
bool draw_cylinders(Draw& d, const PlantConfig& ref, double mass_kg, const Scales& k, PlantConfig& c) {
  const double s = k.s;
  const GeometryConfig& g = c.geometry;
  JointRanges ref_ranges;
  std::string why;
  if (!compute_stroke_limits(ref, ref_ranges, why)) return false;
  for (int j = 0; j < kJoints; ++j) {
    double a = 0.0, b = 0.0;
    const double span = ref_ranges.q_upper[j] - ref_ranges.q_lower[j];
    const double lo = ref_ranges.q_lower[j] + d.uniform(0.0, 0.03) * span;
    const double hi = ref_ranges.q_upper[j] - d.uniform(0.0, 0.03) * span;
    if (!cylinder_length(g, j, lo, a) || !cylinder_length(g, j, hi, b)) return false;
    CylinderConfig& y = c.cylinders[j];
    const CylinderConfig& ry = ref.cylinders[j];
    y.length_min_m = std::min(a, b);
    y.length_max_m = std::max(a, b);
    // Areas ~ s^2.5: force ~ s^4 (mass s^3 times arm s) over moment arms ~ s and the lower
    // working pressure of small machines. Small machines carry one boom cylinder.
    double bore = ry.bore_m * std::pow(s, 1.25) * d.factor(0.04);
    y.count = ry.count;
    if (j == kBoom && mass_kg < 12000.0) {
      y.count = 1;
      bore *= std::sqrt(2.0);
    }
    y.bore_m = bore;
    y.rod_m = bore * (ry.rod_m / ry.bore_m) * d.factor(0.03);
    y.dead_volume_m3 = ry.dead_volume_m3 * s * s * s * d.factor(0.2);
    y.coulomb_friction_n = ry.coulomb_friction_n * std::pow(s, 2.5) * d.factor(0.25);
    y.viscous_friction_ns_m = ry.viscous_friction_ns_m * std::pow(s, 2.5) * d.factor(0.25);
    y.seal_pressure_friction_m = ry.seal_pressure_friction_m * d.factor(0.3);
    y.stribeck_ratio = d.uniform(1.15, 1.5);
  }
  return true;
}

// Link masses, centres of mass and inertias.
void draw_links(Draw& d, const PlantConfig& ref, const Scales& k, PlantConfig& c) {
  const double s = k.s;
  const std::array<double, kJoints> ls{k.sb, k.ss, k.ss};
  for (int j = 0; j < kJoints; ++j) {
    LinkConfig& l = c.links[j];
    const LinkConfig& rl = ref.links[j];
    const double m = d.factor(0.1);
    l.mass_kg = rl.mass_kg * s * s * s * m;
    l.com_m = scaled(rl.com_m, ls[j]);
    l.inertia_kgm2 = rl.inertia_kgm2 * std::pow(ls[j], 5.0) * m;
  }
}

// The pump, the oil and the valves (flows, timing, dead zones); returns the drawn wear, which
// the port valves' seat leakage uses too.
double draw_hydraulics(Draw& d, const PlantConfig& ref, double mass_kg, double s, PlantConfig& c) {
  // Hydraulics: relief pressure from ~28 MPa (7 t) to ~35 MPa (25 t and up).
  HydraulicConfig& h = c.hydraulics;
  const double relief = std::clamp(28e6 + (mass_kg - 7000.0) / 18000.0 * 6.3e6, 26e6, 35e6) * d.factor(0.03);
  h.relief_pressure_pa = relief;
  h.ls_margin_pa = d.uniform(2.0e6, 3.0e6);
  h.bulk_modulus_pa = d.uniform(0.8e9, 1.2e9);
  h.air_fraction = d.uniform(0.001, 0.006);
  h.line_loss_pa = d.uniform(0.4e6, 0.8e6);
  h.pump_efficiency = d.uniform(0.85, 0.92);
  // Wear: 0 = new, 1 = worn (clearances about twice: leakage ~ c^3 about ten times).
  const double wear = d.uniform(0.0, 1.0);
  double flow_sum = 0.0;
  for (int j = 0; j < kJoints; ++j) {
    CylinderConfig& y = c.cylinders[j];
    const CylinderConfig& ry = ref.cylinders[j];
    ValveConfig& v = c.valves[j];
    const ValveConfig& rv = ref.valves[j];
    y.leakage_m3_s_pa = 2e-14 * s * (1.0 + 9.0 * wear);
    v.centre_leakage_m3_s_pa = 1e-14 * s * (1.0 + 9.0 * wear);
    // Flows keep the reference's stroke times: area x stroke relative to the reference.
    const double area = y.count * y.bore_m * y.bore_m / (ry.count * ry.bore_m * ry.bore_m);
    const double stroke = (y.length_max_m - y.length_min_m) / (ry.length_max_m - ry.length_min_m);
    const double rod_area = y.count * (y.bore_m * y.bore_m - y.rod_m * y.rod_m) /
                            (ry.count * (ry.bore_m * ry.bore_m - ry.rod_m * ry.rod_m));
    v.flow_extend_m3_s = rv.flow_extend_m3_s * area * stroke * d.factor(0.08);
    v.flow_retract_m3_s = rv.flow_retract_m3_s * rod_area * stroke * d.factor(0.08);
    flow_sum += std::max(v.flow_extend_m3_s, v.flow_retract_m3_s);
    v.opening_exponent = d.uniform(1.1, 1.5);
    v.regeneration = rv.regeneration > 0.0 ? rv.regeneration * d.factor(0.3) : 0.0;
    // Valve timing and the dead zone seen from the command, per direction. Wear of the pilot
    // stage and the spool (friction, contamination) raises the floor of the timing draws, so the
    // worn corner of the field (hysteresis 9 %, dead time 60 ms, spool lag 150 ms together) is
    // drawn, while a new machine may still have any figure of the range.
    v.hysteresis = d.uniform(0.02 + 0.6 * wear * (kHysteresisMax - 0.02), kHysteresisMax);
    v.deadzone_pos = d.uniform(0.15, 0.32) - 0.5 * v.hysteresis;
    v.deadzone_neg = d.uniform(0.15, 0.32) - 0.5 * v.hysteresis;
    v.spool_tau_s = d.uniform(0.05 + 0.6 * wear * 0.10, 0.15);
    v.dead_time_s = d.uniform(0.02 + 0.6 * wear * 0.04, 0.06);
  }
  // The pump gives the two largest valves together about what they ask (as the references do).
  h.pump_flow_max_m3_s = std::min(0.7 * flow_sum * d.factor(0.1), 0.1);
  h.pump_power_w = ref.hydraulics.pump_power_w * (h.pump_flow_max_m3_s / ref.hydraulics.pump_flow_max_m3_s) *
                   d.factor(0.1);
  return wear;
}

// Sensor mountings (hidden offsets, either axis, either sign, the cab's too), sites scaled.
void draw_sensor_mounting(Draw& d, const PlantConfig& ref, const Scales& k, PlantConfig& c) {
  const double s = k.s, sb = k.sb, ss = k.ss;
  for (int i = 0; i < kSensors; ++i) {
    SensorConfig& y = c.sensors[i];
    const double sc = i == kBoomSensor ? sb : i == kCabSensor ? s : ss;
    y.position_m = scaled(ref.sensors[i].position_m, sc);
    y.alpha_rad = i == kCabSensor ? 0.0 : d.uniform(-12.0, 12.0) * kDeg;
    y.axis = d.coin() ? SensorAxis::kPitch : SensorAxis::kRoll;
    y.sign = d.coin() ? 1 : -1;
    y.bias_rad = d.uniform(-0.1, 0.1) * kDeg;
    y.other_axis_rad = d.uniform(-1.0, 1.0) * kDeg;
    y.phase_s = d.uniform(0.0, 9.9e-3);
  }
}

// The valve block's port valves, from a stream of their own so every other draw of a seed stays
// what it was: port reliefs 5-10 % above the main relief (their override 8-15 %), make-up checks
// cracking 0.02-0.05 MPa below tank with 0.05-0.15 MPa more at the port's rated flow (the valves
// are sized by flow, so no size scaling beyond that); the poppet seats leak nothing when new and
// up to 5e-14 m^3/(s Pa) (half a worn spool land's) at full wear.
void draw_port_valves(std::uint64_t seed, double s, double wear, HydraulicConfig& h) {
  Draw pv(seed ^ 0x9E3779B97F4A7C15ull);
  h.port_relief_ratio = pv.uniform(1.05, 1.10);
  h.port_relief_override = pv.uniform(0.08, 0.15);
  h.makeup_cracking_pa = pv.uniform(0.02e6, 0.05e6);
  h.makeup_dp_pa = pv.uniform(0.05e6, 0.15e6);
  h.port_valve_leakage_m3_s_pa = 5e-14 * s * wear;
}

// One draw; `ok` false when the drawn linkage does not close over its strokes. The draws come in
// a fixed order from one stream (a member is its seed), so the steps below keep that order.
PlantConfig draw_plant(std::uint64_t seed, double mass_kg, bool& ok) {
  Draw d(seed);
  const PlantConfig ref = reference_plant();
  PlantConfig c = ref;
  Scales k;
  k.s = std::cbrt(mass_kg / kRefMassKg);
  const double s = k.s;
  // Boom and stick proportions vary a little around the scaled reference.
  k.sb = s * d.factor(0.04);
  k.ss = s * d.factor(0.06);
  draw_geometry(d, ref, k, c);
  ok = draw_cylinders(d, ref, mass_kg, k, c);
  if (!ok) return c;
  draw_links(d, ref, k, c);
  const double wear = draw_hydraulics(d, ref, mass_kg, s, c);
  draw_sensor_mounting(d, ref, k, c);
  // Soil scaled with the bucket (width ~ s, depth forces ~ s^2).
  c.soil.x_min_m = ref.soil.x_min_m * s;
  c.soil.cutting_n_per_m *= s * s;
  c.soil.bearing_n_per_m *= s * s;
  c.soil.damping_ns_per_m2 *= s * s;
  // The earthmoving soil: the bucket (width ~ s, heaped capacity ~ s^3) and the profile.
  c.soil.length_m = ref.soil.length_m * s;
  c.soil.bucket_width_m = ref.soil.bucket_width_m * s;
  draw_port_valves(seed, s, wear, c.hydraulics);
  c.soil.bucket_capacity_m3 = ref.soil.bucket_capacity_m3 * s * s * s;
  c.soil.load_com_m = scaled(ref.soil.load_com_m, s);
  return c;
}

// The soil's loose density [kg/m^3] (what fills the bucket).
double loose_density(const SoilConfig& s) {
  return s.unit_weight_n_m3 / 9.80665 / s.swell_factor;
}

// The member's sensors and soil, from their own stream of the seed: adding these dimensions left
// every earlier draw (geometry, hydraulics, valves, mounting) of a member as it was.
void draw_sensors_and_soil(std::uint64_t seed, PlantConfig& c) {
  Draw d(seed ^ 0x2545F4914F6CDD1Dull);
  // A quarter of the machines carry the cheap retrofit sensor: accelerometer only, no gyro, no
  // compensation of the acceleration it reads as tilt.
  if (d.uniform(0.0, 1.0) < kFamilyAccelerometerShare) {
    c.inclinometer.model = InclinometerModel::kAccelerometer;
    c.inclinometer.dynamic_compensation = 0.0;
    c.inclinometer.rate_frame = false;
  }
  const double loam_density = loose_density(c.soil);
  const double pick = d.uniform(0.0, 3.0);
  const SoilMaterial material = pick < 1.0   ? SoilMaterial::kLoam
                                : pick < 2.0 ? SoilMaterial::kStiffClay
                                             : SoilMaterial::kSandGravel;
  family_soil(material, c.soil);
  // Each site differs a little from its class's figures.
  SoilConfig& s = c.soil;
  s.unit_weight_n_m3 *= d.factor(0.04);
  s.cohesion_pa *= d.factor(0.15);
  s.adhesion_pa *= d.factor(0.15);
  s.friction_angle_rad += d.uniform(-2.0, 2.0) * kDeg;
  // The bucket is sized to the machine (width ~ s, capacity ~ s^3, done by draw_plant) and to the
  // material, as a dealer picks it: the same payload, so a denser loose material gets a smaller
  // bucket (Caterpillar Performance Handbook, bucket selection by material density).
  const double ratio = std::min(1.0, loam_density / loose_density(s));
  s.bucket_capacity_m3 *= ratio;
  s.bucket_width_m *= std::cbrt(ratio);
}

}  // namespace

void family_soil(SoilMaterial material, SoilConfig& s) {
  s.material = material;
  switch (material) {
    case SoilMaterial::kOther:
    case SoilMaterial::kLoam:
      // The ze205e plant's medium clay loam (the SoilConfig defaults).
      s.material = SoilMaterial::kLoam;
      s.unit_weight_n_m3 = 18.0e3;
      s.cohesion_pa = 12.0e3;
      s.friction_angle_rad = 28.0 * kDeg;
      s.tool_friction_rad = 18.0 * kDeg;
      s.adhesion_pa = 5.0e3;
      s.swell_factor = 1.25;
      s.repose_angle_rad = 35.0 * kDeg;
      s.body_modulus_n_m3 = 3.0e7;
      break;
    case SoilMaterial::kStiffClay:
      s.unit_weight_n_m3 = 20.0e3;
      s.cohesion_pa = 40.0e3;
      s.friction_angle_rad = 20.0 * kDeg;
      s.tool_friction_rad = 12.0 * kDeg;
      s.adhesion_pa = 16.0e3;
      s.swell_factor = 1.35;
      s.repose_angle_rad = 40.0 * kDeg;
      s.body_modulus_n_m3 = 5.0e7;
      break;
    case SoilMaterial::kSandGravel:
      s.unit_weight_n_m3 = 20.0e3;
      s.cohesion_pa = 0.0;
      s.friction_angle_rad = 36.0 * kDeg;
      s.tool_friction_rad = 24.0 * kDeg;
      s.adhesion_pa = 0.0;
      s.swell_factor = 1.12;
      s.repose_angle_rad = 34.0 * kDeg;
      s.body_modulus_n_m3 = 6.0e7;
      break;
  }
}

namespace {

double mass_for(std::uint64_t seed) {
  Draw d(seed ^ 0x5DEECE66Dull);
  // Log-uniform in 5-40 t: as many small as large machines per factor of size.
  return 5000.0 * std::exp(d.uniform(0.0, std::log(8.0)));
}

}  // namespace

double family_operating_mass_kg(std::uint64_t seed) {
  return mass_for(seed);
}

PlantConfig make_family_plant(std::uint64_t seed) {
  const double mass = mass_for(seed);
  const std::string spec = "family:" + std::to_string(seed);
  std::string last_error = "no draw";
  for (std::uint64_t attempt = 0; attempt < 32; ++attempt) {
    bool ok = false;
    PlantConfig c = draw_plant(seed * 1000003ull + attempt, mass, ok);
    if (!ok) continue;
    draw_sensors_and_soil(seed, c);
    c.name = "family-" + std::to_string(seed);
    // Written by the plant file's own writer and read back through its reader: the family's
    // plants pass exactly the validation a hand-written plant file does, and can be saved as one.
    try {
      PlantConfig checked = load_plant_from_string(plant_to_yaml(c), spec);
      checked.source_file = spec;
      return checked;
    } catch (const PlantConfigError& e) {
      last_error = e.what();
    }
  }
  throw PlantConfigError(spec, 0, 0, "(family)", "the generator found no valid plant: " + last_error);
}

}  // namespace exc::sim
