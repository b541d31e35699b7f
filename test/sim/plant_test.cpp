#include "exc/sim/plant.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "exc/core/arm_model.hpp"
#include "exc/sim/plant_family.hpp"
#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

using test::kDeg;

// Time [s] for joint j to cross from one stroke end to 98 % of the range at full duty `dir`.
double stroke_time(Plant& p, int j, double dir, const std::array<double, kJoints>& pose) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> start = pose;
  start[j] = dir > 0 ? lim.lower[j] : lim.upper[j];
  p.set_pose(start);
  std::array<double, kJoints> d{0, 0, 0};
  d[j] = dir;
  p.set_duty(d);
  const double range = lim.upper[j] - lim.lower[j];
  for (int k = 1; k < 10000; ++k) {
    p.step();
    const double th = p.theta()[j];
    const double frac = dir > 0 ? (th - lim.lower[j]) / range : (lim.upper[j] - th) / range;
    if (frac > 0.98) return k * p.config().timestep_s;
  }
  return 1e9;
}

TEST(Plant, KinematicsAgreeWithMuJoCoAndTheArmModel) {
  Plant p(test::no_load());
  const exc::core::ArmParameters truth = p.true_arm_parameters();
  EXPECT_DOUBLE_EQ(truth.l1_m, 5.746);
  EXPECT_DOUBLE_EQ(truth.l2_m, 2.938);
  const auto lim = p.joint_limits();
  int n = 0;
  for (double a : {0.1, 0.5, 0.9})
    for (double b : {0.1, 0.5, 0.9})
      for (double c : {0.2, 0.8}) {
        std::array<double, kJoints> th{};
        const std::array<double, 3> f{a, b, c};
        for (int j = 0; j < kJoints; ++j) th[j] = lim.lower[j] + f[j] * (lim.upper[j] - lim.lower[j]);
        p.set_pose(th);
        const auto theta = p.theta();
        const exc::core::JointVector tv(theta[0], theta[1], theta[2]);
        const exc::core::ArmPose pose = exc::core::forward_kinematics(truth, tv);
        const auto g = p.frame_origin_s0(2);
        const auto tip = p.frame_origin_s0(3);
        // Stick end (Eq. 2) and tip within 1 mm of MuJoCo's own body and site positions.
        EXPECT_NEAR(pose.stick_end_m.x(), g[0], 1e-3);
        EXPECT_NEAR(pose.stick_end_m.y(), g[1], 1e-3);
        EXPECT_NEAR(pose.bucket_tip_m.x(), tip[0], 1e-3);
        EXPECT_NEAR(pose.bucket_tip_m.y(), tip[1], 1e-3);
        // Boom/stick pin F at l1 from C.
        const auto f_pin = p.frame_origin_s0(1);
        EXPECT_NEAR(std::hypot(f_pin[0], f_pin[1]), truth.l1_m, 1e-9);
        // MuJoCo's tendons are the linkage's cylinder lengths.
        for (int j = 0; j < 2; ++j) {
          double len = 0.0;
          ASSERT_TRUE(cylinder_length(p.config().geometry, j, theta_to_q(j, theta[j]), len));
          EXPECT_NEAR(p.tendon_length(j), len, 1e-9);
        }
        ++n;
      }
  EXPECT_EQ(n, 18);
}

TEST(Plant, TendonJacobianIsTheMomentArm) {
  Plant p(test::no_load());
  for (int j = 0; j < 2; ++j) {
    double arm = 0.0;
    ASSERT_TRUE(cylinder_moment_arm(p.config().geometry, j, p.data()->qpos[j], arm));
    EXPECT_NEAR(p.data()->ten_J[j * p.model()->nv + j], arm, 1e-6);
  }
}

// The plant computes what MuJoCo's accelerometer sensors read itself (MuJoCo's sensor stage also
// built every body's forces: a tenth of the step's instructions). Its simulated model carries no
// sensors, and its specific forces are bit for bit those of MuJoCo's accelerometers on the viewer
// model (mjcf(), which keeps them) put in the state each step starts from, with the step's
// actuator forces, applied forces (bucket cylinder, soil) and bucket load.
TEST(Plant, AccelerometersAreMuJoCosBitForBitWithoutItsSensorStage) {
  Plant p(load_plant(test::plant_file("ze205e")));  // with its earthmoving soil
  EXPECT_EQ(p.model()->nsensor, 0);
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string& xml = p.mjcf();
  ASSERT_EQ(mj_makeEmptyFileVFS(vfs.get(), "twin.xml", static_cast<int>(xml.size())), 0);
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), "twin.xml")], xml.data(), xml.size());
  char err[1000] = "";
  mjModel* m = mj_loadXML("twin.xml", vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  ASSERT_NE(m, nullptr) << err;
  mjData* d = mj_makeData(m);
  ASSERT_EQ(m->nsensor, kSensors);
  ASSERT_EQ(m->nbody, p.model()->nbody);
  const mjModel* pm = p.model();
  const mjData* pd = p.data();
  const int nv = m->nv;
  int compared = 0, differing = 0;
  double largest = 0.0;
  for (int k = 0; k < 4000; ++k) {  // 4 s, every valve moving, the bucket into the soil and out
    const double t = 1e-3 * k;
    p.set_duty({0.7 * std::sin(2.0 * std::numbers::pi * t / 4.0),
                -0.7 * std::sin(2.0 * std::numbers::pi * t / 3.0),
                0.7 * std::sin(2.0 * std::numbers::pi * t / 2.0)});
    mju_copy(d->qpos, pd->qpos, m->nq);
    mju_copy(d->qvel, pd->qvel, nv);
    mju_copy(d->qacc_warmstart, pd->qacc_warmstart, nv);
    p.step();
    mju_copy(d->ctrl, pd->ctrl, m->nu);
    mju_copy(d->qfrc_applied, pd->qfrc_applied, nv);
    mju_copy(m->body_mass, pm->body_mass, m->nbody);
    mju_copy(m->body_ipos, pm->body_ipos, 3 * m->nbody);
    mju_copy(m->body_inertia, pm->body_inertia, 3 * m->nbody);
    mj_forward(m, d);
    for (int i = 0; i < kSensors; ++i) {
      const mjtNum* s = d->sensordata + m->sensor_adr[i];
      const auto f = p.specific_force(i);
      for (int c = 0; c < 3; ++c) {
        ++compared;
        if (std::memcmp(&s[c], &f[static_cast<std::size_t>(c)], sizeof(double)) != 0) {
          ++differing;
          largest = std::max(largest, std::abs(s[c] - f[static_cast<std::size_t>(c)]));
        }
      }
    }
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  EXPECT_EQ(compared, 4000 * kSensors * 3);
  EXPECT_EQ(differing, 0) << "largest difference " << largest << " m/s^2";
}

TEST(Plant, HoldsStillAtZeroDuty) {
  Plant p(test::no_load());
  const auto before = p.theta();
  for (int k = 0; k < 5000; ++k) p.step();  // 5 s
  const auto after = p.theta();
  for (int j = 0; j < kJoints; ++j) EXPECT_NEAR(after[j], before[j], 0.05 * kDeg) << "joint " << j;
}

TEST(Plant, StrokeTimesAtFullDutyMatchThe20TonClass) {
  Plant p(test::no_load());
  const std::array<double, kJoints> pose{0.35, 1.2, 1.0};
  const double boom_up = stroke_time(p, kBoom, 1.0, pose);
  const double boom_down = stroke_time(p, kBoom, -1.0, pose);
  const double stick_out = stroke_time(p, kStick, 1.0, pose);
  const double stick_in = stroke_time(p, kStick, -1.0, pose);
  const double curl = stroke_time(p, kBucket, 1.0, pose);
  const double dump = stroke_time(p, kBucket, -1.0, pose);
  std::printf(
      "stroke times [s]: boom up %.2f down %.2f, stick out %.2f in %.2f, bucket curl %.2f dump %.2f\n",
      boom_up, boom_down, stick_out, stick_in, curl, dump);
  EXPECT_GE(boom_up, 3.0);
  EXPECT_LE(boom_up, 4.5);
  EXPECT_GE(stick_out, 2.5);
  EXPECT_LE(stick_out, 4.0);
  EXPECT_GE(stick_in, 2.5);
  EXPECT_LE(stick_in, 4.0);
  // Published 20 t figures: boom down 1.8-2.5 s class, bucket 2-4 s; retract beats extend
  // where the rod side is the meter-in side.
  EXPECT_GE(boom_down, 1.5);
  EXPECT_LE(boom_down, 4.0);
  EXPECT_GE(curl, 2.0);
  EXPECT_LE(curl, 4.5);
  EXPECT_GE(dump, 1.5);
  EXPECT_LT(dump, curl);
}

TEST(Plant, SmallMachineStrokeTimesArePlausible) {
  Plant p(test::no_load("xe75d"));
  const std::array<double, kJoints> pose{0.35, 1.2, 1.0};
  for (int j = 0; j < kJoints; ++j)
    for (double dir : {1.0, -1.0}) {
      const double t = stroke_time(p, j, dir, pose);
      EXPECT_GT(t, 1.5) << j << " " << dir;
      EXPECT_LT(t, 5.0) << j << " " << dir;
    }
}

TEST(Plant, DeadZoneAndLagAreVisible) {
  Plant p(test::no_load());
  const double dz = p.config().valves[kStick].deadzone_neg;
  const auto start = p.theta();
  p.set_duty({0.0, -(dz - 0.04), 0.0});
  for (int k = 0; k < 1000; ++k) p.step();
  EXPECT_NEAR(p.theta()[kStick], start[kStick], 0.05 * kDeg);  // inside the dead zone: nothing
  p.set_pose(start);
  p.set_duty({0.0, -1.0, 0.0});
  double t_move = -1.0;
  for (int k = 1; k < 1000 && t_move < 0; ++k) {
    p.step();
    if (std::abs(p.omega()[kStick]) > 0.02) t_move = k * 1e-3;
  }
  // Nothing before the dead time; then spool lag and pressure build-up before it gets going.
  EXPECT_GT(t_move, p.config().valves[kStick].dead_time_s + 0.01);
  EXPECT_LT(t_move, 0.3);
}

TEST(Plant, ConstantDutySweepShowsOmegaDependingOnTheta) {
  // Fig. 3(a): at constant PWM the cylinder speed is about constant, the joint speed is not.
  Plant p(test::no_load());
  const auto lim = p.joint_limits();
  p.set_pose({0.35, lim.upper[kStick], 1.0});
  p.set_duty({0.0, -0.7, 0.0});
  double w_min = 1e9, w_max = 0.0;
  for (int k = 0; k < 8000; ++k) {
    p.step();
    const double th = p.theta()[kStick];
    const double frac = (th - lim.lower[kStick]) / (lim.upper[kStick] - lim.lower[kStick]);
    if (frac > 0.15 && frac < 0.85 && k > 500) {
      w_min = std::min(w_min, std::abs(p.omega()[kStick]));
      w_max = std::max(w_max, std::abs(p.omega()[kStick]));
    }
  }
  std::printf("stick sweep at -70 %%: |omega| %.3f .. %.3f rad/s\n", w_min, w_max);
  EXPECT_GT(w_min, 0.1);
  EXPECT_GT(w_max / w_min, 1.2);
}

TEST(Plant, FlowSharingSlowsSimultaneousMotion) {
  Plant p(test::no_load());
  const std::array<double, kJoints> pose{0.2, 1.6, 0.6};
  auto speed = [&](const std::array<double, kJoints>& duty) {
    p.set_pose(pose);
    p.set_duty(duty);
    for (int k = 0; k < 800; ++k) p.step();
    return std::abs(p.omega()[kStick]);
  };
  const double alone = speed({0.0, -1.0, 0.0});
  const double shared = speed({1.0, -1.0, 1.0});
  EXPECT_LT(shared, 0.8 * alone);
  EXPECT_LT(p.truth().flow_share, 0.9);
}

TEST(Plant, SoilResistsTheBucket) {
  // The original tip model (the earthmoving soil has its own tests in soil_test.cpp).
  PlantConfig c = load_plant(test::plant_file("ze205e"));
  c.soil.model = SoilModel::kTip;
  Plant p(c);
  // Boom down with the tip in front of the machine: the tip goes below the surface and the soil
  // pushes back.
  p.set_pose({0.0, 1.9, 0.6});
  p.set_duty({-0.8, 0.0, 0.0});
  double max_up = 0.0;
  for (int k = 0; k < 4000; ++k) {
    p.step();
    max_up = std::max(max_up, p.truth().soil_force_n[1]);
  }
  const Truth t = p.truth();
  EXPECT_GT(t.tip_depth_m, 0.0);
  EXPECT_GT(max_up, 1e4);
  EXPECT_LT(t.tip_depth_m, 0.8);
  EXPECT_NEAR(t.soil_surface_z_m, c.soil.surface_z_m - c.geometry.boom_foot_world_m.z, 1e-12);
}

TEST(Plant, MjcfNamesTheModelParts) {
  Plant p(test::no_load());
  const std::string& x = p.mjcf();
  for (const char* s : {"<tendon>", "boom_cyl", "stick_cyl", "accelerometer", "name=\"soil\"", "range="})
    EXPECT_NE(x.find(s), std::string::npos) << s;
  EXPECT_EQ(p.model()->njnt, 3);
  EXPECT_EQ(p.model()->ntendon, 2);
}

// ---- stops, boom-down regeneration, bucket dump, dead zones (docs/PLANT.md) ---------------------

// Boom at full duty from near its lower stop, arm stretched out, then duty 0: what the boom does
// after the cut. Returns the time until it stays within 0.2 deg of where it ends [s] and the
// largest speed against the motion after the cut relative to the speed before [-].
std::pair<double, double> boom_stop(Plant& p, double duty) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  pose[kBoom] = duty > 0 ? lim.lower[kBoom] + 0.2 : lim.upper[kBoom] - 0.2;
  p.set_pose(pose);
  p.set_duty({duty, 0.0, 0.0});
  for (int k = 0; k < 1200; ++k) p.step();
  const double speed = std::abs(p.omega()[kBoom]);
  p.set_duty({0.0, 0.0, 0.0});
  std::vector<double> th;
  double rebound = 0.0;
  for (int k = 0; k < 4000; ++k) {
    p.step();
    th.push_back(p.theta()[kBoom]);
    rebound = std::max(rebound, -std::copysign(1.0, duty) * p.omega()[kBoom]);
  }
  double settle = 0.0;
  for (std::size_t i = 0; i < th.size(); ++i)
    if (std::abs(th[i] - th.back()) > 0.2 * kDeg) settle = (static_cast<double>(i) + 1.0) * 1e-3;
  return {settle, rebound / speed};
}

TEST(Plant, BoomStopsWithAShortBounce) {
  // The first plant's boom rang for ~5 s (zeta 0.03-0.045) and rebounded at 90 % of its speed. A real
  // boom bounces once or twice: settled within 0.2 deg in well under 2 s, rebound well below the
  // speed it had.
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    for (double duty : {1.0, -1.0}) {
      const auto [settle, rebound] = boom_stop(p, duty);
      std::printf("%s boom stop at duty %+.0f: settled in %.2f s, rebound %.2f of the speed\n", name, duty,
                  settle, rebound);
      EXPECT_LT(settle, 2.0) << name << " " << duty;
      EXPECT_LT(rebound, 0.6) << name << " " << duty;
    }
  }
}

TEST(Plant, SmallMachineBoomLowersFasterByRegeneration) {
  // Published up/down stroke-time ratios are 1.6-1.7 (CAT 323F, Hyundai R300LC-9S); the XE75D
  // gets there by regeneration (bore oil refilling the rod side), not by a larger pump flow.
  PlantConfig c = test::no_load("xe75d");
  ASSERT_GT(c.valves[kBoom].regeneration, 0.0);
  Plant p(c);
  const std::array<double, kJoints> pose{0.35, 1.2, 1.0};
  const double up = stroke_time(p, kBoom, 1.0, pose);
  const double down = stroke_time(p, kBoom, -1.0, pose);
  EXPECT_GT(up / down, 1.35);
  EXPECT_LT(up / down, 1.9);
  c.valves[kBoom].regeneration = 0.0;
  Plant without(c);
  EXPECT_GT(stroke_time(without, kBoom, -1.0, pose), 1.2 * down);
}

TEST(Plant, BucketDumpNearFullCurlStaysNearTwoRadPerSecond) {
  // The first plant: 3.6 rad/s at the start of a dump from full curl; published ~2 rad/s at most.
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    const auto lim = p.joint_limits();
    p.set_pose({lim.upper[kBoom] - 0.15, 1.2, lim.upper[kBucket]});
    p.set_duty({0.0, 0.0, -1.0});
    double peak = 0.0;
    for (int k = 0; k < 1500; ++k) {
      p.step();
      peak = std::max(peak, std::abs(p.omega()[kBucket]));
    }
    EXPECT_LT(peak, 2.3) << name;
    EXPECT_GT(peak, 1.0) << name;
  }
}

TEST(Plant, DeadZonesSeenFromTheCommandAreInsideThePublishedRange) {
  for (const char* name : {"ze205e", "xe75d"}) {
    const PlantConfig c = test::no_load(name);
    for (int j = 0; j < kJoints; ++j)
      for (bool pos : {true, false}) {
        const double dz = effective_deadzone(c.valves[j], pos);
        EXPECT_GE(dz, published::kDeadzone.lo) << name << " " << j << " " << pos;
        EXPECT_LE(dz, published::kDeadzone.hi) << name << " " << j << " " << pos;
      }
  }
}

// ---- the valve block's make-up checks, port reliefs and trapped-oil leakage ----------------------

namespace valve_block {

struct StopFigures {
  double p_min_pa = 1e12;  // lowest chamber pressure of the boom over the drive and the stop
  double p_max_pa = 0.0;   // highest
  double coast_deg = 0.0;  // travel after the cut until the boom first turns
};

// Mid-stroke full-speed boom stop, the arm stretched out: drive 1.0 s at `duty` from 0.2 rad off
// the stop the motion leaves, then duty 0 for 3 s.
StopFigures full_speed_stop(Plant& p, double duty) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  pose[kBoom] = duty > 0 ? lim.lower[kBoom] + 0.2 : lim.upper[kBoom] - 0.2;
  p.set_pose(pose);
  StopFigures f;
  auto watch = [&] {
    const Truth t = p.truth();
    f.p_min_pa = std::min({f.p_min_pa, t.p_a_pa[kBoom], t.p_b_pa[kBoom]});
    f.p_max_pa = std::max({f.p_max_pa, t.p_a_pa[kBoom], t.p_b_pa[kBoom]});
  };
  p.set_duty({duty, 0.0, 0.0});
  for (int k = 0; k < 1000; ++k) p.step(), watch();
  const double th0 = p.theta()[kBoom];
  p.set_duty({0.0, 0.0, 0.0});
  bool turned = false;
  for (int k = 0; k < 3000; ++k) {
    p.step(), watch();
    if (!turned && std::copysign(1.0, duty) * p.omega()[kBoom] < 0.0) {
      turned = true;
      f.coast_deg = std::abs(p.theta()[kBoom] - th0) / kDeg;
    }
  }
  return f;
}

}  // namespace valve_block

TEST(Plant, MakeUpChecksKeepTheBoomChambersAboveTankThroughAFullSpeedStop) {
  // Without make-up checks the chamber the coasting piston leaves fell to 0 (below the return
  // line's pressure) for up to 0.6 s. A make-up check refills it from tank once it is its cracking
  // pressure below tank; the drop across it at the flows of a stop is ~0.1 MPa.
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    const double floor = p.config().hydraulics.tank_pressure_pa - 0.15e6;
    for (double duty : {1.0, -1.0}) {
      const auto f = valve_block::full_speed_stop(p, duty);
      std::printf("%s boom stop %+.0f: chambers %.3f .. %.2f MPa, coast %.2f deg\n", name, duty,
                  f.p_min_pa / 1e6, f.p_max_pa / 1e6, f.coast_deg);
      EXPECT_GE(f.p_min_pa, floor) << name << " " << duty;
    }
  }
}

TEST(Plant, BoomDownStrokeAtSixtyPercentDoesNotCavitateTheRodSide) {
  // ze205e lowered its boom at 60 % duty with the rod side at 0.0 MPa for 95 % of the stroke: the
  // running-away load outran the meter-in flow and nothing refilled the rod side.
  Plant p(test::no_load("ze205e"));
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  pose[kBoom] = lim.upper[kBoom] - 0.05;
  p.set_pose(pose);
  p.set_duty({-0.6, 0.0, 0.0});
  const double floor = p.config().hydraulics.tank_pressure_pa - 0.15e6;
  double p_min = 1e12;
  int below = 0, n = 0;
  while (p.theta()[kBoom] > lim.lower[kBoom] + 0.1 && n < 10000) {
    p.step();
    ++n;
    const Truth t = p.truth();
    p_min = std::min({p_min, t.p_a_pa[kBoom], t.p_b_pa[kBoom]});
    below += t.p_b_pa[kBoom] < floor ? 1 : 0;
  }
  std::printf("ze205e boom down at 60 %%: %d ms, rod side below %.2f MPa for %d ms, lowest %.3f MPa\n", n,
              floor / 1e6, below, p_min / 1e6);
  EXPECT_LT(n, 10000);
  EXPECT_GE(p_min, floor);
}

TEST(Plant, PortReliefsNotTheMainReliefCapAFullSpeedStop) {
  // The chamber the coasting piston squeezes is relieved by its port relief, set a little above
  // the main relief (the pump never gets there), and never beyond that relief's override.
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    const HydraulicConfig& h = p.config().hydraulics;
    const double port = h.relief_pressure_pa * h.port_relief_ratio;
    double p_max = 0.0;
    for (double duty : {1.0, -1.0}) p_max = std::max(p_max, valve_block::full_speed_stop(p, duty).p_max_pa);
    std::printf("%s: highest boom chamber pressure %.2f MPa (main relief %.2f, port relief %.2f MPa)\n", name,
                p_max / 1e6, h.relief_pressure_pa / 1e6, port / 1e6);
    // ze205e's boom-down stop reaches the main relief (the old clamp); xe75d's stays below it.
    if (std::string(name) == "ze205e") {
      EXPECT_GT(p_max, h.relief_pressure_pa + 0.5e6) << name;
    }
    EXPECT_LE(p_max, port * (1.0 + h.port_relief_override) + 0.2e6) << name;
  }
}

namespace stops {

// The bucket (boom raised) curled at full duty from 0.3 rad off its curl stop for 2.5 s (pressed
// against the stop for most of it), the spool centred for 3 s, then a full dump for 0.8 s (as
// exc-bench plant_realism). Also the same dump from the curl stop with nothing trapped.
struct PressedCurl {
  double pressed_pa = 0.0, after_3s_pa = 0.0, peak_rad_s = 0.0, rested_peak_rad_s = 0.0;
};
PressedCurl pressed_curl(Plant& p) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  pose[kBoom] = lim.upper[kBoom] - 0.15;
  pose[kBucket] = lim.upper[kBucket] - 0.3;
  p.set_pose(pose);
  PressedCurl r;
  auto run = [&](int ms, double duty, double& peak) {
    p.set_duty({0.0, 0.0, duty});
    for (int k = 0; k < ms; ++k) {
      p.step();
      peak = std::max(peak, std::abs(p.omega()[kBucket]));
    }
  };
  double unused = 0.0;
  run(2500, 1.0, unused);
  r.pressed_pa = p.truth().p_a_pa[kBucket];
  run(3000, 0.0, unused);
  r.after_3s_pa = p.truth().p_a_pa[kBucket];
  run(800, -1.0, r.peak_rad_s);
  pose[kBucket] = lim.upper[kBucket];
  p.set_pose(pose);
  run(800, -1.0, r.rested_peak_rad_s);
  return r;
}

// The boom at full duty from 0.2 rad off its stop (arm stretched out) for the plant_realism drive
// time, then duty 0: zeta from the decrement of the first two peaks about where it ends.
double boom_stop_zeta(Plant& p, double duty) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  pose[kBoom] = duty > 0 ? lim.lower[kBoom] + 0.2 : lim.upper[kBoom] - 0.2;
  p.set_pose(pose);
  p.set_duty({duty, 0.0, 0.0});
  const int drive_ms =
      static_cast<int>(std::min(1500.0, 0.45 * (lim.upper[kBoom] - lim.lower[kBoom]) / 0.7 * 1e3));
  for (int k = 0; k < drive_ms; ++k) p.step();
  p.set_duty({0.0, 0.0, 0.0});
  std::vector<double> th, w;
  for (int k = 0; k < 4000; ++k) {
    p.step();
    th.push_back(p.theta()[kBoom]);
    w.push_back(p.omega()[kBoom]);
  }
  double final = 0.0;
  for (std::size_t i = th.size() - 500; i < th.size(); ++i) final += th[i] / 500.0;
  std::vector<std::size_t> ext;
  for (std::size_t i = 1; i < w.size(); ++i)
    if ((w[i - 1] > 0) != (w[i] > 0)) {
      if (!ext.empty() && std::abs(th[i] - th[ext.back()]) < 0.005 * kDeg) continue;
      ext.push_back(i);
    }
  if (ext.size() < 3) return 0.0;
  const double x1 = std::abs(th[ext[0]] - final), x3 = std::abs(th[ext[2]] - final);
  const double dlt = std::log(x1 / x3);
  return dlt / std::sqrt(4.0 * std::numbers::pi * std::numbers::pi + dlt * dlt);
}

}  // namespace stops

TEST(Plant, DumpAfterAPressedCurlStopDoesNotLurch) {
  // The bore trapped at the relief after a pressed curl used to meet a supply that drove the rod
  // side to the relief before the bore had vented: the next dump started at 2.8-3.0 rad/s, 40 %
  // above the same dump with nothing trapped. The pump's pressure rise from standby (its
  // upstroke) gives the meter-out the time to vent the bore first.
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    const stops::PressedCurl r = stops::pressed_curl(p);
    std::printf("%s: bore pressed %.1f MPa, 3 s later %.1f MPa; dump peak %.2f rad/s (from rest %.2f)\n",
                name, r.pressed_pa / 1e6, r.after_3s_pa / 1e6, r.peak_rad_s, r.rested_peak_rad_s);
    EXPECT_LT(r.peak_rad_s, 2.2) << name;
    EXPECT_LT(r.peak_rad_s, 1.15 * r.rested_peak_rad_s) << name;
  }
}

TEST(Plant, BoomUpStopRingsWithTheDampingOfAValveControlledCylinder) {
  // After a full-speed boom-up stop the boom rang on its oil springs at zeta 0.075-0.085, damped by
  // little but seal friction; the hose walls' viscoelastic share of the compliance brings it into
  // the 0.1-0.3 of a loaded valve-controlled cylinder (docs/PLANT.md).
  for (const char* name : {"ze205e", "xe75d"}) {
    Plant p(test::no_load(name));
    const double zeta = stops::boom_stop_zeta(p, 1.0);
    std::printf("%s boom up stop: zeta %.3f\n", name, zeta);
    EXPECT_GE(zeta, 0.1) << name;
    EXPECT_LE(zeta, 0.3) << name;
  }
}

}  // namespace
}  // namespace exc::sim
