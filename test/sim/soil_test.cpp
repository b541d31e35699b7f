// The earthmoving soil (exc/sim/soil.hpp, docs/SOIL.md): the fundamental earthmoving equation
// against values computed by hand (an independent brute-force script, see each test), a drag at a
// known depth, capacity and spill, dumping and the spoil pile, mass conservation, determinism,
// the allocation-free step, and a closed-loop dig through CAN frames judged by the plant's truth.
#include "exc/sim/soil.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "exc/can/j1939.hpp"
#include "exc/core/arm_model.hpp"
#include "exc/sim/plant.hpp"
#include "exc/sim/sim_bus.hpp"
#include "sim_test_util.hpp"

// Heap allocations counted while armed (the soil runs inside the plant's step).
#include "../support/malloc_counter.hpp"

namespace exc::sim {
namespace {

using test::kDeg;
constexpr double kPi = 3.14159265358979323846;

// The soil of the hand computations: gamma 18 kN/m^3, c 12 kPa, phi 28 deg, delta 18 deg,
// c_a 5 kPa, q 0 (the shipped defaults).
SoilConfig hand_soil() {
  SoilConfig s;
  s.unit_weight_n_m3 = 18000.0;
  s.cohesion_pa = 12000.0;
  s.friction_angle_rad = 28.0 * kDeg;
  s.tool_friction_rad = 18.0 * kDeg;
  s.adhesion_pa = 5000.0;
  s.surcharge_pa = 0.0;
  return s;
}

// A flat soil at S0 z = 0 from x = 3 m over 9 m, 2 cm cells, bucket 1.2 m wide, 1 m^3 heaped.
SoilConfig flat_soil() {
  SoilConfig s = hand_soil();
  s.surface_z_m = 2.0;  // world; with the boom foot at world z 2 m: S0 z = 0
  s.x_min_m = 3.0;
  s.length_m = 9.0;
  s.resolution_m = 0.02;
  s.bucket_width_m = 1.2;
  s.bucket_capacity_m3 = 1.0;
  return s;
}
constexpr double kFootZ = 2.0;

// Drags the edge in a straight line from (x0, z0) to (x1, z1) at `speed`, 1 ms steps, the bucket
// at Theta = `theta` (blade 35 deg further).
void drag(Soil& soil, double x0, double z0, double x1, double z1, double speed, double theta) {
  const double len = std::hypot(x1 - x0, z1 - z0);
  const int n = std::max(1, static_cast<int>(std::ceil(len / (speed * 1e-3))));
  const double vx = (x1 - x0) / (n * 1e-3), vz = (z1 - z0) / (n * 1e-3);
  for (int k = 0; k <= n; ++k) {
    EdgeState e;
    e.x_m = x0 + (x1 - x0) * k / n;
    e.z_m = z0 + (z1 - z0) * k / n;
    e.vx_m_s = vx;
    e.vz_m_s = vz;
    e.bucket_angle_rad = theta;
    e.blade_rad = theta + 35.0 * kDeg;
    (void)soil.step(e, 1e-3);
  }
}

// ---- the equation ----------------------------------------------------------------------------

// Hand values (docs/SOIL.md "Cutting resistance"): Eqs. (S2)-(S6) typed in again and evaluated in Python
// at alpha 45 deg, beta 30 deg.
TEST(EarthmovingEquation, FactorsMatchTheHandComputation) {
  const EarthmovingFactors f = earthmoving_factors(45.0 * kDeg, 30.0 * kDeg, 28.0 * kDeg, 18.0 * kDeg);
  EXPECT_NEAR(f.n_gamma, 1.3514925756, 1e-9);
  EXPECT_NEAR(f.n_c, 2.0601522996, 1e-9);
  EXPECT_NEAR(f.n_ca, 0.3711397199, 1e-9);
  EXPECT_NEAR(f.n_q, 2.7029851513, 1e-9);
  EXPECT_NEAR(f.n_a, 0.7540680773, 1e-9);
}

// Minimum over beta by a 1e-5 rad brute-force scan in the same script.
TEST(EarthmovingEquation, ForceMatchesTheHandComputationAndGrowsWithDepthWidthSpeed) {
  const SoilConfig s = hand_soil();
  const CutResistance base = fundamental_earthmoving_force(s, 0.3, 1.2, 0.0, 45.0 * kDeg);
  EXPECT_NEAR(base.force_n, 11748.281, 0.05);
  EXPECT_NEAR(base.beta_rad, 0.65255, 2e-3);
  EXPECT_NEAR(base.horizontal_n, 12267.795, 0.05);
  EXPECT_NEAR(base.vertical_n, 3533.608, 0.05);
  // Depth: twice as deep, 2.44x the force (the weight term goes with d^2).
  const CutResistance deep = fundamental_earthmoving_force(s, 0.6, 1.2, 0.0, 45.0 * kDeg);
  EXPECT_NEAR(deep.force_n, 28701.151, 0.05);
  // Width: exactly proportional.
  const CutResistance wide = fundamental_earthmoving_force(s, 0.3, 2.4, 0.0, 45.0 * kDeg);
  EXPECT_NEAR(wide.force_n, 2.0 * base.force_n, 1e-6 * base.force_n);
  // Speed: the inertia term (gamma v^2 / g) d N_a.
  const CutResistance fast = fundamental_earthmoving_force(s, 0.3, 1.2, 1.5, 45.0 * kDeg);
  EXPECT_NEAR(fast.force_n, 12936.775, 0.05);
  EXPECT_GT(fast.force_n, base.force_n);
  // No depth, no force.
  EXPECT_EQ(fundamental_earthmoving_force(s, 0.0, 1.2, 1.0, 45.0 * kDeg).force_n, 0.0);
}

TEST(EarthmovingEquation, SteeperRakeCutsHarder) {
  const SoilConfig s = hand_soil();
  double last = 0.0;
  for (double a : {20.0, 45.0, 70.0, 90.0}) {
    const double h = fundamental_earthmoving_force(s, 0.3, 1.2, 0.5, a * kDeg).horizontal_n;
    EXPECT_GT(h, last) << a;
    last = h;
  }
}

// ---- material --------------------------------------------------------------------------------

TEST(Soil, FlatInitialSurfaceAndPiecewiseProfile) {
  const Soil flat(flat_soil(), kFootZ);
  EXPECT_EQ(flat.cells(), 450);
  EXPECT_NEAR(flat.dx(), 0.02, 1e-12);
  EXPECT_NEAR(flat.x0(), 3.01, 1e-12);
  EXPECT_NEAR(flat.surface_z(7.0), 0.0, 1e-12);
  SoilConfig c = flat_soil();
  c.profile_points = 3;
  c.profile_x_m[0] = 4.0, c.profile_z_m[0] = -1.0;
  c.profile_x_m[1] = 6.0, c.profile_z_m[1] = -0.5;
  c.profile_x_m[2] = 8.0, c.profile_z_m[2] = -1.5;
  const Soil shaped(c, kFootZ);
  EXPECT_NEAR(shaped.surface_z(3.5), -1.0, 1e-12);
  EXPECT_NEAR(shaped.surface_z(5.01), -0.7475, 1e-9);
  EXPECT_NEAR(shaped.surface_z(7.01), -1.005, 1e-9);
  EXPECT_NEAR(shaped.surface_z(11.0), -1.5, 1e-12);
}

TEST(Soil, DragAtAKnownDepthRemovesThePredictedAreaAndFillsTheBucket) {
  Soil soil(flat_soil(), kFootZ);
  const double m0 = soil.material_mass_kg();
  // 15 cm deep from x = 8 to 6 m, towards the machine, bucket curled enough to hold (150 deg).
  drag(soil, 8.0, 0.5, 8.0, -0.15, 0.3, 150.0 * kDeg);  // penetrate
  drag(soil, 8.0, -0.15, 6.0, -0.15, 0.5, 150.0 * kDeg);
  // Removed: 2 m x 0.15 m, within a cell (0.02 x 0.15) at each end.
  EXPECT_NEAR(soil.excavated_area_m2(), 0.30, 0.006);
  EXPECT_NEAR(soil.surface_z(7.0), -0.15, 1e-9);
  EXPECT_NEAR(soil.surface_z(5.0), 0.0, 1e-12);
  // Bucket: bank volume x swell, loose.
  const double expect_m3 = soil.excavated_area_m2() * 1.2 * 1.25;
  EXPECT_NEAR(soil.load_m3(), expect_m3, 1e-9);
  EXPECT_NEAR(soil.fill_fraction(), expect_m3 / 1.0, 1e-9);
  EXPECT_GT(soil.fill_fraction(), 0.4);
  EXPECT_NEAR(soil.material_mass_kg(), m0, 1e-9 * m0);
}

TEST(Soil, ResistanceOfADragFollowsTheEquation) {
  Soil soil(flat_soil(), kFootZ);
  drag(soil, 8.0, 0.5, 8.0, -0.3, 0.3, 150.0 * kDeg);
  // One step moving towards the machine at 0.5 m/s, 30 cm deep, blade at Theta + 35 = 170 deg:
  // rake 10 deg clamped... use a blade pointing 135 deg (rake 45 deg).
  EdgeState e;
  e.x_m = 7.9995;
  e.z_m = -0.3;
  e.vx_m_s = -0.5;
  e.bucket_angle_rad = 100.0 * kDeg;
  e.blade_rad = 135.0 * kDeg;
  const SoilStepResult r = soil.step(e, 1e-3);
  EXPECT_NEAR(r.depth_m, 0.3, 1e-9);
  EXPECT_NEAR(r.rake_rad, 45.0 * kDeg, 1e-9);
  const CutResistance c = fundamental_earthmoving_force(flat_soil(), 0.3, 1.2, 0.5, 45.0 * kDeg);
  const double g = 0.5 / std::sqrt(0.25 + 0.1 * 0.1);                    // rest_speed regularisation, 0.1 m/s
  EXPECT_NEAR(r.force_n[0], g * c.horizontal_n, 1e-6 * c.horizontal_n);  // against the travel (-x)
  EXPECT_NEAR(r.force_n[1], -g * c.vertical_n, 1e-6 * c.horizontal_n);   // pulled in
  EXPECT_GT(r.force_n[0], 10000.0);
}

TEST(Soil, FillSaturatesAtCapacityAndTheRestStaysInFrontOfTheEdge) {
  Soil soil(flat_soil(), kFootZ);
  const double m0 = soil.material_mass_kg();
  // 0.4 m x 4 m x 1.2 m x 1.25 = 2.4 m^3 loose: more than twice the heaped capacity.
  drag(soil, 10.0, 0.5, 10.0, -0.4, 0.3, 150.0 * kDeg);
  drag(soil, 10.0, -0.4, 6.0, -0.4, 0.5, 150.0 * kDeg);
  EXPECT_DOUBLE_EQ(soil.fill_fraction(), 1.0);
  EXPECT_DOUBLE_EQ(soil.load_m3(), 1.0);
  // The surplus lies as loose material ahead of the edge (x < 6 m, the travel direction) ...
  double loose_ahead = 0.0, loose_behind = 0.0;
  for (int i = 0; i < soil.cells(); ++i) {
    const double x = soil.x0() + soil.dx() * i;
    (x < 6.0 ? loose_ahead : loose_behind) += soil.cell_loose_m(i) * soil.dx();
  }
  EXPECT_GT(loose_ahead * 1.2, 1.0);  // m^3 loose: 2.4 - 1.0 minus what was re-cut into the trench
  EXPECT_LT(loose_behind, 0.05 * loose_ahead);
  EXPECT_GT(soil.surface_z(5.85), 0.0);  // a heap in front of the bucket
  // ... and nothing is lost.
  EXPECT_NEAR(soil.material_mass_kg(), m0, 1e-9 * m0);
}

TEST(Soil, MaterialPushedPastTheStripsEndLeavesItInsteadOfStackingOnTheEndCell) {
  // The soak found it: a full bucket dragged towards the cab past x_min pushed its surplus onto
  // the first cell as a 225 m column. Now it leaves the strip, counted, and no cell towers.
  Soil soil(flat_soil(), kFootZ);
  const double m0 = soil.material_mass_kg();
  drag(soil, 5.0, 0.5, 5.0, -0.4, 0.3, 150.0 * kDeg);
  drag(soil, 5.0, -0.4, 2.5, -0.4, 0.5, 150.0 * kDeg);  // out through the near end (x0 = 3 m)
  EXPECT_GT(soil.off_strip_kg(), 0.0);
  double highest = -1e9;
  for (int i = 0; i < soil.cells(); ++i)
    highest = std::max(highest, soil.surface_z(soil.x0() + soil.dx() * i));
  EXPECT_LT(highest, 1.0) << "a cell towers over the 0 m surface";
  EXPECT_NEAR(soil.material_mass_kg(), m0, 1e-9 * m0);
  soil.reset();
  EXPECT_EQ(soil.off_strip_kg(), 0.0);
}

TEST(Soil, DumpingEmptiesTheBucketAndRaisesTheSurfaceAtTheDumpPointAtItsAngleOfRepose) {
  Soil soil(flat_soil(), kFootZ);
  const double m0 = soil.material_mass_kg();
  drag(soil, 6.0, 0.5, 6.0, -0.3, 0.3, 150.0 * kDeg);
  drag(soil, 6.0, -0.3, 4.5, -0.3, 0.5, 150.0 * kDeg);
  const double load = soil.load_kg();
  ASSERT_GT(load, 500.0);
  // Out of the ground and over to x = 10 m, still curled: nothing leaves.
  drag(soil, 4.5, -0.3, 4.5, 1.5, 0.5, 150.0 * kDeg);
  drag(soil, 4.5, 1.5, 10.0, 1.5, 1.0, 150.0 * kDeg);
  EXPECT_DOUBLE_EQ(soil.load_kg(), load);
  EXPECT_NEAR(soil.surface_z(10.0), 0.0, 1e-12);
  // Open the bucket over 1.5 s from 150 to 10 deg at the dump point.
  for (int k = 0; k <= 1500; ++k) {
    EdgeState e;
    e.x_m = 10.0;
    e.z_m = 1.5;
    e.bucket_angle_rad = (150.0 - 140.0 * k / 1500.0) * kDeg;
    e.blade_rad = e.bucket_angle_rad + 35.0 * kDeg;
    (void)soil.step(e, 1e-3);
  }
  EXPECT_EQ(soil.load_kg(), 0.0);
  EXPECT_GT(soil.surface_z(10.0), 0.3);  // the spoil pile
  EXPECT_NEAR(soil.surface_z(8.0), 0.0, 1e-12);
  // Its flanks stand at no more than the angle of repose (35 deg), and at about it.
  double steepest = 0.0;
  for (int i = 0; i + 1 < soil.cells(); ++i)
    if (soil.cell_loose_m(i) > 0.0 || soil.cell_loose_m(i + 1) > 0.0)
      steepest =
          std::max(steepest, std::abs(soil.cell_surface_z(i + 1) - soil.cell_surface_z(i)) / soil.dx());
  EXPECT_LE(steepest, std::tan(35.0 * kDeg) + 1e-6);
  EXPECT_GT(steepest, std::tan(30.0 * kDeg));
  EXPECT_NEAR(soil.material_mass_kg(), m0, 1e-9 * m0);
  // Cutting into the pile again takes the loose material first (lighter per volume).
  drag(soil, 10.0, 1.5, 10.0, 0.1, 0.3, 150.0 * kDeg);
  drag(soil, 10.0, 0.1, 9.6, 0.1, 0.5, 150.0 * kDeg);
  EXPECT_GT(soil.load_kg(), 0.0);
  EXPECT_NEAR(soil.material_mass_kg(), m0, 1e-9 * m0);
}

TEST(Soil, DeviationFromADesignLine) {
  SoilConfig c = flat_soil();
  Soil soil(c, kFootZ);
  // A flat surface at 0 against the line z = -0.1 over [4, 6]: 0.1 everywhere.
  SurfaceDeviation d = soil.deviation_from_line({4.0, -0.1}, {6.0, -0.1});
  EXPECT_EQ(d.samples, 100);
  EXPECT_NEAR(d.rms_m, 0.1, 1e-12);
  EXPECT_NEAR(d.max_abs_m, 0.1, 1e-12);
  EXPECT_NEAR(d.mean_m, 0.1, 1e-12);
  // Grade it: drag the edge along the line, then the deviation is what the cells keep.
  drag(soil, 6.2, 0.3, 6.2, -0.1, 0.3, 150.0 * kDeg);
  drag(soil, 6.2, -0.1, 3.8, -0.1, 0.3, 150.0 * kDeg);
  d = soil.deviation_from_line({6.0, -0.1}, {4.0, -0.1});
  EXPECT_LT(d.max_abs_m, 1e-9);
  EXPECT_EQ(soil.deviation_from_line({20.0, 0.0}, {21.0, 0.0}).samples, 0);
}

TEST(Soil, ResetRestoresTheInitialSurface) {
  Soil soil(flat_soil(), kFootZ);
  const double m0 = soil.material_mass_kg();
  drag(soil, 6.0, 0.5, 6.0, -0.3, 0.3, 150.0 * kDeg);
  drag(soil, 6.0, -0.3, 4.5, -0.3, 0.5, 150.0 * kDeg);
  soil.reset();
  EXPECT_EQ(soil.load_kg(), 0.0);
  EXPECT_EQ(soil.excavated_area_m2(), 0.0);
  EXPECT_EQ(soil.material_mass_kg(), m0);
}

TEST(Soil, StepDoesNotAllocate) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  Soil soil(flat_soil(), kFootZ);
  g_allocations = 0;
  g_armed = true;
  drag(soil, 10.0, 0.5, 10.0, -0.4, 0.3, 150.0 * kDeg);
  drag(soil, 10.0, -0.4, 6.0, -0.4, 0.5, 150.0 * kDeg);  // fills and spills
  drag(soil, 6.0, -0.4, 6.0, 1.0, 0.5, 150.0 * kDeg);
  drag(soil, 6.0, 1.0, 6.0, 1.0, 0.5, 10.0 * kDeg);  // dumps
  std::array<double, kSoilProfileSamples> z{};
  double x0 = 0.0, dx = 0.0;
  soil.sample_profile(z, x0, dx);
  (void)soil.deviation_from_line({4.0, 0.0}, {8.0, 0.0});
  g_armed = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_NEAR(x0, soil.x0(), 1e-12);
  EXPECT_NEAR(x0 + dx * (kSoilProfileSamples - 1), soil.x_end(), 1e-9);
}

// ---- the plant: a closed-loop dig through CAN frames -------------------------------------------

constexpr std::int64_t kMs = 1'000'000;

// A minimal daemon: reads the inclinometer frames, turns them into joint angles by Eq. (1) with
// the true parameters, and drives the valves towards joint targets that follow a tip path
// (inverse kinematics each cycle), one PLC command frame per 10 ms.
struct DigDaemon {
  SimBus& bus;
  const PlantConfig& cfg;
  core::ArmParameters arm;
  core::JointLimits limits;
  std::uint8_t counter = 0;
  std::array<exc::can::CanFrame, 64> rx{};
  std::array<double, kSensors> phi{};
  std::array<bool, kSensors> seen{};

  DigDaemon(SimBus& b, const PlantConfig& c)
      : bus(b), cfg(c), arm(b.true_arm_parameters()), limits(b.true_joint_limits()) {}

  void read() {
    const std::size_t n = bus.drain(rx);
    for (std::size_t k = 0; k < n; ++k) {
      exc::can::SlopeReading r;
      if (exc::can::decode_ssi2(rx[k], r) != exc::can::DecodeStatus::kOk) continue;
      for (int i = 0; i < kSensors; ++i)
        if (cfg.sensors[i].address == r.source) {
          phi[i] =
              cfg.sensors[i].sign * (cfg.sensors[i].axis == SensorAxis::kPitch ? r.pitch_rad : r.roll_rad);
          seen[i] = true;
        }
    }
  }
  core::JointVector measured() const {
    return core::joint_angles_from_sensors(arm, core::SensorAngles(phi[0], phi[1], phi[2], phi[3]));
  }
  void send(std::array<double, 3> duty, bool enable) {
    exc::can::PlcCommand c;
    for (int j = 0; j < 3; ++j)
      c.duty[j] = static_cast<std::int16_t>(std::lround(1000.0 * std::clamp(duty[j], -1.0, 1.0)));
    c.enable = enable;
    c.counter = counter;
    counter = static_cast<std::uint8_t>((counter + 1) & 0x0F);
    (void)bus.send(exc::can::encode_plc_command(c));
    bus.advance(10 * kMs);
  }
  // One cycle towards the tip target (x, z) at bucket angle Theta. Returns false if unreachable.
  bool track(double x, double z, double theta_b) {
    read();
    core::JointVector target;
    if (core::inverse_kinematics_tip(arm, limits, Eigen::Vector2d(x, z), theta_b, target) !=
        core::IkStatus::kOk)
      return false;
    const core::JointVector th = measured();
    std::array<double, 3> duty{};
    for (int j = 0; j < 3; ++j) {
      // Proportional with a dead-zone offset: a crude operator, but a closed loop.
      const double e = target[j] - th[j];
      duty[j] = std::abs(e) < 0.004 ? 0.0 : std::copysign(0.25, e) + 4.0 * e;
    }
    send(duty, true);
    return true;
  }
};

struct DigRecord {
  std::array<double, 2> peak_force_n{};  // largest |cylinder force| boom, stick, drag and lift
  double fill_fraction = 0.0;
  double excavated_m2 = 0.0;
  double mass_change_kg = 0.0;
  std::array<double, kSoilProfileSamples> profile{};
  Truth last;
  bool reached = true;
};

// Tip path in S0 (the surface is at S0 z = -2 m): above the ground at x = 7 m, in to 0.35 m,
// drag 2 m towards the machine opening the bucket angle, curl, lift out. 3 s per leg.
DigRecord dig(PlantConfig cfg, std::uint64_t seed) {
  SimBus bus(cfg, seed);
  DigDaemon d(bus, cfg);
  DigRecord rec;
  d.read();
  d.send({0, 0, 0}, false);
  d.send({0, 0, 0}, true);
  const double m0 = bus.plant().soil() != nullptr ? bus.plant().soil()->material_mass_kg() : 0.0;
  struct Leg {
    double x, z, th;
  };
  const std::array<Leg, 6> legs{{{7.0, -1.4, 80 * kDeg},
                                 {7.0, -1.6, 80 * kDeg},
                                 {7.0, -2.35, 80 * kDeg},
                                 {5.0, -2.35, 120 * kDeg},
                                 {4.8, -2.2, 175 * kDeg},
                                 {4.8, -0.8, 175 * kDeg}}};
  // First settle onto the start of the path.
  for (int k = 0; k < 300; ++k) rec.reached &= d.track(legs[0].x, legs[0].z, legs[0].th);
  for (std::size_t leg = 1; leg < legs.size(); ++leg) {
    const Leg& a = legs[leg - 1];
    const Leg& b = legs[leg];
    for (int k = 1; k <= 300; ++k) {
      const double u = k / 300.0;
      rec.reached &= d.track(a.x + u * (b.x - a.x), a.z + u * (b.z - a.z), a.th + u * (b.th - a.th));
      if (leg >= 3) {
        const Truth t = bus.truth();
        for (int j = 0; j < 2; ++j)
          rec.peak_force_n[j] = std::max(rec.peak_force_n[j], std::abs(t.cylinder_force_n[j]));
      }
    }
  }
  for (int k = 0; k < 100; ++k) rec.reached &= d.track(legs.back().x, legs.back().z, legs.back().th);
  rec.last = bus.truth();
  if (const Soil* s = bus.plant().soil()) {
    rec.fill_fraction = s->fill_fraction();
    rec.excavated_m2 = s->excavated_area_m2();
    rec.mass_change_kg = s->material_mass_kg() - m0;
  }
  rec.profile = rec.last.soil_profile_z_m;
  return rec;
}

TEST(SoilPlant, ClosedLoopDigThroughCanFramesCutsFillsAndLoadsTheCylinders) {
  const PlantConfig with = load_plant(test::plant_file("ze205e"));
  ASSERT_EQ(with.soil.model, SoilModel::kEarthmoving);
  PlantConfig without = with;
  without.soil.model = SoilModel::kNone;
  const DigRecord soil = dig(with, 3);
  const DigRecord air = dig(without, 3);
  ASSERT_TRUE(soil.reached);
  ASSERT_TRUE(air.reached);
  std::printf(
      "dig: fill %.2f, excavated %.3f m^2, peak boom %.0f / %.0f N, stick %.0f / %.0f N (soil / air)\n",
      soil.fill_fraction, soil.excavated_m2, soil.peak_force_n[0], air.peak_force_n[0], soil.peak_force_n[1],
      air.peak_force_n[1]);
  // Soil was cut and is in the bucket, which ends out of the ground.
  EXPECT_GT(soil.excavated_m2, 0.2);
  EXPECT_GT(soil.fill_fraction, 0.25);
  EXPECT_LT(soil.last.tip_depth_m, 0.0);
  EXPECT_GT(soil.last.bucket_load_kg, 300.0);
  EXPECT_NEAR(soil.mass_change_kg, 0.0, 1e-6 * soil.last.soil_mass_kg);
  // The truth's profile shows the cut.
  double lowest = 0.0;
  for (double z : soil.profile) lowest = std::min(lowest, z);
  EXPECT_LT(lowest, -2.15);
  // The cylinders feel the cut and the load.
  EXPECT_GT(soil.peak_force_n[0], 1.1 * air.peak_force_n[0]);
  EXPECT_GT(soil.peak_force_n[1], 1.3 * air.peak_force_n[1]);
  EXPECT_EQ(air.fill_fraction, 0.0);
}

TEST(SoilPlant, DeterministicPerSeed) {
  const PlantConfig cfg = load_plant(test::plant_file("ze205e"));
  const DigRecord a = dig(cfg, 11);
  const DigRecord b = dig(cfg, 11);
  EXPECT_EQ(a.profile, b.profile);
  EXPECT_EQ(a.last.bucket_load_kg, b.last.bucket_load_kg);
  EXPECT_EQ(a.last.theta_rad, b.last.theta_rad);
  EXPECT_EQ(a.peak_force_n, b.peak_force_n);
}

TEST(SoilPlant, TheLoadWeighsOnTheBoomAndResetEmptiesIt) {
  PlantConfig cfg = load_plant(test::plant_file("ze205e"));
  Plant p(cfg);
  const std::array<double, 3> pose{0.35, 1.75, 2.4};
  p.set_pose(pose);
  const double empty_hold = p.truth().cylinder_force_n[kBoom];
  // Fill the bucket by dragging its soil directly (the plant's edge is elsewhere).
  Soil* s = p.soil();
  ASSERT_NE(s, nullptr);
  drag(*s, 8.0, 0.0, 8.0, -2.4, 0.3, 150.0 * kDeg);
  drag(*s, 8.0, -2.4, 5.0, -2.4, 0.5, 150.0 * kDeg);
  ASSERT_GT(s->load_kg(), 800.0);
  p.step();  // the plant writes the load into the bucket body
  p.set_pose(pose);
  const double loaded_hold = p.truth().cylinder_force_n[kBoom];
  EXPECT_GT(std::abs(loaded_hold), std::abs(empty_hold) + 0.5 * s->load_kg() * 9.81);
  p.reset_soil();
  p.set_pose(pose);
  EXPECT_NEAR(p.truth().cylinder_force_n[kBoom], empty_hold, 1e-6 * std::abs(empty_hold));
  EXPECT_EQ(p.truth().bucket_load_kg, 0.0);
}

TEST(SoilPlant, TheBucketPushedDownIsCarriedByItsBody) {
  // Boom down at 80 % from 0.6 m above the surface, the tip in front of the machine: the edge
  // cuts in, then floor and back bear on the soil and stop the arm inside the bucket's depth.
  PlantConfig c = load_plant(test::plant_file("ze205e"));
  Plant p(c);
  p.set_pose({0.4, 1.9, 0.6});
  ASSERT_GT(p.truth().tip_m[1] - p.truth().soil_surface_z_m, 0.5);
  p.set_duty({-0.8, 0.0, 0.0});
  double max_up = 0.0;
  for (int k = 0; k < 4000; ++k) {
    p.step();
    max_up = std::max(max_up, p.truth().soil_force_n[1]);
  }
  const Truth t = p.truth();
  EXPECT_NEAR(p.soil()->material_mass_kg(), t.soil_mass_kg, 1e-9 * t.soil_mass_kg);
  std::printf("pushed down: depth %.3f m, largest upward force %.0f N\n", t.tip_depth_m, max_up);
  EXPECT_GT(t.tip_depth_m, 0.05);
  EXPECT_LT(t.tip_depth_m, 0.8);
  EXPECT_GT(max_up, 5e4);
  EXPECT_LT(std::abs(t.omega_rad_s[kBoom]), 0.01);  // held, not sinking
}

TEST(SoilPlant, DiggingThroughTheBusDoesNotAllocate) {
#ifdef EXC_NO_INTERPOSE
  GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
#endif
  // The lock-step hot path with the edge in the ground, cutting, filling and spilling.
  const PlantConfig cfg = load_plant(test::plant_file("ze205e"));
  SimBus bus(cfg, 5);
  DigDaemon d(bus, cfg);
  d.read();
  d.send({0, 0, 0}, false);
  d.send({0, 0, 0}, true);
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(d.track(7.0, -1.6, 80 * kDeg));
  g_allocations = 0;
  g_armed = true;
  for (int k = 0; k < 300; ++k) (void)d.track(7.0, -1.6 - 0.8 * k / 300.0, 80 * kDeg);
  for (int k = 0; k < 300; ++k) (void)d.track(7.0 - 2.0 * k / 300.0, -2.4, (80.0 + 40.0 * k / 300.0) * kDeg);
  const Truth t = bus.truth();
  g_armed = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(t.bucket_load_kg, 100.0);
}

TEST(SoilPlant, OldTipModelStaysSelectable) {
  PlantConfig cfg = load_plant(test::plant_file("ze205e"));
  cfg.soil.model = SoilModel::kTip;
  Plant p(cfg);
  EXPECT_EQ(p.soil(), nullptr);
  EXPECT_EQ(p.truth().bucket_fill_fraction, 0.0);
}

}  // namespace
}  // namespace exc::sim
