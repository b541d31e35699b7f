#include "exc/sim/hydraulics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

// The hydraulics alone, with the cylinders held (velocity given by the test).
struct Rig {
  PlantConfig cfg = load_plant(test::plant_file("ze205e"));
  JointRanges ranges;
  std::unique_ptr<Hydraulics> h;
  std::array<double, kJoints> len{};
  Rig() {
    std::string why;
    EXPECT_TRUE(compute_stroke_limits(cfg, ranges, why)) << why;
    h = std::make_unique<Hydraulics>(cfg, ranges);
    for (int j = 0; j < kJoints; ++j)
      len[j] = 0.5 * (cfg.cylinders[j].length_min_m + cfg.cylinders[j].length_max_m);
    h->reset(len, {1e5, 1e5, 2e4});
  }
  void run(double seconds, const std::array<double, kJoints>& vel = {0, 0, 0}) {
    for (int k = 0; k < static_cast<int>(seconds / cfg.timestep_s); ++k) h->step(cfg.timestep_s, len, vel);
  }
};

TEST(Hydraulics, DeadZoneKeepsTheSpoolShut) {
  Rig r;
  const double dz = r.cfg.valves[kStick].deadzone_pos;
  r.h->set_duty({0.0, dz - 0.05, 0.0});
  r.run(0.5);
  EXPECT_EQ(r.h->state(kStick).spool, 0.0);
  r.h->set_duty({0.0, dz + 0.15, 0.0});
  r.run(0.5);
  EXPECT_GT(std::abs(r.h->state(kStick).spool), 0.05);
  // Positive stick duty (theta_2 up, stick out) retracts the stick cylinder.
  EXPECT_LT(r.h->state(kStick).spool, 0.0);
}

TEST(Hydraulics, SpoolFollowsWithDeadTimeAndLag) {
  Rig r;
  const ValveConfig& v = r.cfg.valves[kBoom];
  r.h->set_duty({1.0, 0.0, 0.0});
  double t_start = -1.0, t63 = -1.0;
  for (int k = 1; k <= 1000; ++k) {
    r.h->step(r.cfg.timestep_s, r.len, {0, 0, 0});
    const double t = k * r.cfg.timestep_s;
    const double s = r.h->state(kBoom).spool;
    if (t_start < 0 && s > 1e-6) t_start = t;
    if (t63 < 0 && s > 1.0 - std::exp(-1.0)) t63 = t;
  }
  EXPECT_NEAR(t_start, v.dead_time_s, 2.5e-3);
  EXPECT_NEAR(t63 - t_start, v.spool_tau_s, 0.01);
}

TEST(Hydraulics, HysteresisDelaysTheReturn) {
  Rig r;
  r.h->set_duty({0.6, 0.0, 0.0});
  r.run(1.0);
  const double open_up = r.h->state(kBoom).spool;
  r.h->set_duty({0.62, 0.0, 0.0});
  r.run(1.0);
  // Lowering the command by less than the hysteresis band leaves the spool where it was.
  r.h->set_duty({0.6, 0.0, 0.0});
  r.run(1.0);
  EXPECT_GT(r.h->state(kBoom).spool, open_up);
}

TEST(Hydraulics, FlowSharingWhenThePumpSaturates) {
  Rig r;
  // Boom alone at full command, moving at the speed the flow allows.
  const double aa = r.h->area_a_m2(kBoom);
  r.h->set_duty({1.0, 0.0, 0.0});
  r.run(1.0, {r.cfg.valves[kBoom].flow_extend_m3_s / aa * 0.9, 0, 0});
  const double q_alone = r.h->state(kBoom).q_in_m3_s;
  EXPECT_GT(q_alone, 0.8 * r.cfg.valves[kBoom].flow_extend_m3_s);
  // All three valves open: they ask for more than the pump gives and share it.
  r.h->set_duty({1.0, -1.0, 1.0});
  r.run(1.0, {0.1, 0.1, 0.1});
  EXPECT_LT(r.h->flow_share(), 0.7);
  EXPECT_LT(r.h->state(kBoom).q_in_m3_s, 0.75 * q_alone);
  double total = 0.0;
  for (int j = 0; j < kJoints; ++j) total += r.h->state(j).q_in_m3_s;
  EXPECT_LE(total, r.cfg.hydraulics.pump_flow_max_m3_s * 1.0001);
}

TEST(Hydraulics, BlockedCylinderRisesToReliefOnly) {
  Rig r;
  r.h->set_duty({0.0, 0.0, 1.0});
  r.run(2.0);  // velocity 0: the cylinder is against a wall
  EXPECT_NEAR(r.h->state(kBucket).p_a_pa, r.cfg.hydraulics.relief_pressure_pa, 0.5e6);
  EXPECT_LE(r.h->state(kBucket).p_a_pa, r.cfg.hydraulics.relief_pressure_pa);
  EXPECT_GT(r.h->state(kBucket).force_n, 0.0);
}

TEST(Hydraulics, ExtendAndRetractAreasDiffer) {
  Rig r;
  const double ratio = r.h->area_a_m2(kStick) / r.h->area_b_m2(kStick);
  EXPECT_NEAR(ratio, 0.14 * 0.14 / (0.14 * 0.14 - 0.1 * 0.1), 1e-9);
  EXPECT_GT(ratio, 1.9);
}

// ---- damping terms and port valves (docs/PLANT.md) -------------------------------------------

TEST(Hydraulics, SealFrictionGrowsWithTheSealedPressure) {
  // Same rod speed, two load pressures: the seals press harder at the higher one.
  auto friction_at = [](double load_n) {
    Rig r;
    r.h->reset(r.len, {load_n, 1e5, 2e4});
    const double v = 0.05;
    r.h->step(r.cfg.timestep_s, r.len, {v, 0, 0});
    const ValveCylinderState& s = r.h->state(kBoom);
    return s.p_a_pa * r.h->area_a_m2(kBoom) - s.p_b_pa * r.h->area_b_m2(kBoom) - s.force_n;
  };
  const double low = friction_at(5e4), high = friction_at(4e5);
  EXPECT_GT(low, 0.0);
  EXPECT_GT(high, low * 1.3);
}

TEST(Hydraulics, FrictionCrossesZeroSmoothly) {
  Rig r;
  auto friction_at = [&](double v) {
    r.h->reset(r.len, {1e5, 1e5, 2e4});
    r.h->step(r.cfg.timestep_s, r.len, {v, 0, 0});
    const ValveCylinderState& s = r.h->state(kBoom);
    return s.p_a_pa * r.h->area_a_m2(kBoom) - s.p_b_pa * r.h->area_b_m2(kBoom) - s.force_n;
  };
  EXPECT_NEAR(friction_at(0.0), 0.0, 1e-6);
  EXPECT_LT(std::abs(friction_at(1e-4)), 0.1 * friction_at(0.05));                // no jump at v = 0
  EXPECT_NEAR(friction_at(-0.02), -friction_at(0.02), 0.01 * friction_at(0.02));  // pressures move a hair
  // Stribeck: near standstill the seals need more than when sliding.
  EXPECT_GT(friction_at(0.008), friction_at(0.08) - 0.06 * r.cfg.cylinders[kBoom].viscous_friction_ns_m);
}

TEST(Hydraulics, WornSpoolLandsLetTheLoadedSideBleed) {
  // Centred spool, cylinder held: the loaded chamber bleeds to tank through the lands, faster on
  // a worn valve (leakage ~ clearance^3).
  auto pressure_after = [](double leak) {
    Rig r;
    r.cfg.valves[kBoom].centre_leakage_m3_s_pa = leak;
    r.cfg.cylinders[kBoom].leakage_m3_s_pa = 0.0;
    r.h = std::make_unique<Hydraulics>(r.cfg, r.ranges);
    r.h->reset(r.len, {3e5, 1e5, 2e4});
    const double p0 = r.h->state(kBoom).p_a_pa;
    r.run(2.0);
    return p0 - r.h->state(kBoom).p_a_pa;
  };
  const double fresh = pressure_after(1e-14), worn = pressure_after(1e-12);
  EXPECT_GT(fresh, 0.0);
  EXPECT_GT(worn, 10.0 * fresh);
}

TEST(Hydraulics, AeratedOilIsSofterAtLowPressure) {
  // The rod side squeezed by the same small stroke, spool centred: with entrained air the
  // pressure rises less near tank pressure, and about as much once the air is compressed.
  auto rise = [](double air, double load_n) {
    Rig r;
    r.cfg.hydraulics.air_fraction = air;
    r.h = std::make_unique<Hydraulics>(r.cfg, r.ranges);
    r.h->reset(r.len, {1e5, load_n, 2e4});
    const double p0 = r.h->state(kStick).p_b_pa;
    r.run(0.01, {0.0, 0.01, 0.0});
    return r.h->state(kStick).p_b_pa - p0;
  };
  EXPECT_LT(rise(0.01, 0.0), 0.8 * rise(0.0, 0.0));     // rod side at 2 MPa
  EXPECT_GT(rise(0.01, -2e5), 0.95 * rise(0.0, -2e5));  // rod side at ~22 MPa
}

}  // namespace
}  // namespace exc::sim
