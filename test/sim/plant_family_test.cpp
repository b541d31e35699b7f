#include "exc/sim/plant_family.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "exc/sim/linkage.hpp"
#include "exc/sim/plant.hpp"
#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

using test::kDeg;

constexpr int kSeeds = 20;

TEST(PlantFamily, EveryMemberIsValidBuildsAndHasItsDrawnRanges) {
  std::set<double> masses;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    PlantConfig c;
    ASSERT_NO_THROW(c = make_family_plant(seed));
    EXPECT_EQ(c.source_file, "family:" + std::to_string(seed));
    const double m = family_operating_mass_kg(seed);
    EXPECT_GE(m, 5000.0);
    EXPECT_LE(m, 40000.0);
    masses.insert(m);
    JointRanges r;
    std::string why;
    ASSERT_TRUE(compute_stroke_limits(c, r, why)) << why;
    for (int j = 0; j < kJoints; ++j) {
      const ValveConfig& v = c.valves[j];
      for (bool pos : {true, false}) {
        EXPECT_GE(effective_deadzone(v, pos), published::kFamilyDeadzone.lo - 1e-9);
        EXPECT_LE(effective_deadzone(v, pos), published::kFamilyDeadzone.hi + 1e-9);
      }
      EXPECT_GE(v.spool_tau_s, published::kFamilySpoolLag.lo);
      EXPECT_LE(v.spool_tau_s, published::kFamilySpoolLag.hi);
      EXPECT_GE(v.dead_time_s, published::kFamilyDeadTime.lo);
      EXPECT_LE(v.dead_time_s, published::kFamilyDeadTime.hi);
      EXPECT_GE(v.hysteresis, published::kFamilyHysteresis.lo);
      EXPECT_LE(v.hysteresis, published::kFamilyHysteresis.hi);
    }
    for (int i = 0; i < kSensors; ++i) {
      EXPECT_LE(std::abs(c.sensors[i].alpha_rad), 12.0 * kDeg);
      EXPECT_TRUE(c.sensors[i].sign == 1 || c.sensors[i].sign == -1);
    }
    EXPECT_EQ(c.sensors[kCabSensor].alpha_rad, 0.0);
    // MuJoCo accepts the generated model, and the arm holds still where it starts.
    c.soil.x_min_m = 1000.0;
    std::unique_ptr<Plant> p;
    ASSERT_NO_THROW(p = std::make_unique<Plant>(c));
    const auto before = p->theta();
    for (int k = 0; k < 1000; ++k) p->step();
    for (int j = 0; j < kJoints; ++j) EXPECT_NEAR(p->theta()[j], before[j], 0.1 * kDeg) << j;
  }
  EXPECT_EQ(static_cast<int>(masses.size()), kSeeds);
}

TEST(PlantFamily, SameSeedSamePlantOtherSeedOtherPlant) {
  const PlantConfig a = make_family_plant(7), b = make_family_plant(7), c = make_family_plant(8);
  EXPECT_EQ(a.geometry.boom_length_m, b.geometry.boom_length_m);
  EXPECT_EQ(a.valves[kStick].deadzone_pos, b.valves[kStick].deadzone_pos);
  EXPECT_EQ(a.sensors[kBoomSensor].alpha_rad, b.sensors[kBoomSensor].alpha_rad);
  EXPECT_NE(a.geometry.boom_length_m, c.geometry.boom_length_m);
}

TEST(PlantFamily, SensorsUseBothAxesAndBothSigns) {
  std::set<int> seen;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const PlantConfig c = make_family_plant(seed);
    for (const SensorConfig& s : c.sensors) seen.insert(static_cast<int>(s.axis) * 2 + (s.sign > 0 ? 1 : 0));
  }
  EXPECT_EQ(seen.size(), 4u);
}

// The field's corners: over many members the family draws both sensor models, all three soils and
// the worn ends of every valve range (each member only through the plant file's writer and reader).
TEST(PlantFamily, DrawsCoverTheFieldsCorners) {
  constexpr int kMany = 200;
  int accelerometer = 0;
  std::map<SoilMaterial, int> soils;
  double hyst_max = 0.0, dead_max = 0.0, lag_max = 0.0, dz_max = 0.0, dz_min = 1.0;
  int worn_corner = 0;  // a joint with hysteresis >= 7 %, dead time >= 45 ms and lag >= 120 ms at once
  for (std::uint64_t seed = 1; seed <= kMany; ++seed) {
    SCOPED_TRACE(seed);
    const PlantConfig c = make_family_plant(seed);
    if (c.inclinometer.model == InclinometerModel::kAccelerometer) {
      ++accelerometer;
      EXPECT_EQ(c.inclinometer.dynamic_compensation, 0.0);
      EXPECT_FALSE(c.inclinometer.rate_frame);
    } else {
      EXPECT_EQ(c.inclinometer.model, InclinometerModel::kFused);
    }
    EXPECT_EQ(c.soil.model, SoilModel::kEarthmoving);
    ++soils[c.soil.material];
    for (const ValveConfig& v : c.valves) {
      hyst_max = std::max(hyst_max, v.hysteresis);
      dead_max = std::max(dead_max, v.dead_time_s);
      lag_max = std::max(lag_max, v.spool_tau_s);
      for (bool pos : {true, false}) {
        dz_max = std::max(dz_max, effective_deadzone(v, pos));
        dz_min = std::min(dz_min, effective_deadzone(v, pos));
      }
      if (v.hysteresis >= 0.07 && v.dead_time_s >= 0.045 && v.spool_tau_s >= 0.12) ++worn_corner;
    }
    // The soil's class decides its character (docs/SOIL.md).
    const SoilConfig& s = c.soil;
    switch (s.material) {
      case SoilMaterial::kLoam:
        EXPECT_NEAR(s.cohesion_pa, 12e3, 0.16 * 12e3);
        break;
      case SoilMaterial::kStiffClay:
        EXPECT_GE(s.cohesion_pa, 30e3);
        EXPECT_GE(s.adhesion_pa, 10e3);
        EXPECT_LE(s.friction_angle_rad, 23.0 * kDeg);
        break;
      case SoilMaterial::kSandGravel:
        EXPECT_EQ(s.cohesion_pa, 0.0);
        EXPECT_EQ(s.adhesion_pa, 0.0);
        EXPECT_GE(s.friction_angle_rad, 33.0 * kDeg);
        EXPECT_GE(s.unit_weight_n_m3, 19e3);
        break;
      case SoilMaterial::kOther:
        ADD_FAILURE() << "a member without a soil class";
        break;
    }
    // The bucket is sized to the machine and the material: the same loose payload per machine size
    // (capacity / s^3 times loose density stays within a few per cent of the loam bucket's).
    const double scale = family_operating_mass_kg(seed) / 25000.0;
    const double loose = s.unit_weight_n_m3 / 9.80665 / s.swell_factor;
    const double payload = s.bucket_capacity_m3 / scale * loose;
    EXPECT_GT(payload, 0.85 * 1.0 * 18e3 / 9.80665 / 1.25) << "bucket too small for the machine";
    EXPECT_LT(payload, 1.15 * 1.0 * 18e3 / 9.80665 / 1.25) << "bucket too large for the machine";
  }
  EXPECT_GE(accelerometer, kMany * 15 / 100);
  EXPECT_LE(accelerometer, kMany * 35 / 100);
  for (SoilMaterial m : {SoilMaterial::kLoam, SoilMaterial::kStiffClay, SoilMaterial::kSandGravel}) {
    EXPECT_GE(soils[m], kMany / 5) << static_cast<int>(m);
  }
  EXPECT_GE(hyst_max, 0.085);
  EXPECT_LE(hyst_max, published::kFamilyHysteresis.hi);
  EXPECT_GE(dead_max, 0.057);
  EXPECT_GE(lag_max, 0.145);
  EXPECT_GE(dz_max, 0.31);
  EXPECT_LE(dz_min, 0.16);
  EXPECT_GE(worn_corner, 3) << "the worn corner of the valve field is (almost) never drawn";
}

TEST(PlantFamily, TheNewDimensionsRoundTripThroughThePlantFile) {
  // One member of each sensor model and each soil, written and read back: nothing lost.
  std::set<std::pair<int, int>> seen;
  for (std::uint64_t seed = 1; seed <= 200 && seen.size() < 6; ++seed) {
    const PlantConfig c = make_family_plant(seed);
    if (!seen.insert({static_cast<int>(c.inclinometer.model), static_cast<int>(c.soil.material)}).second)
      continue;
    SCOPED_TRACE(seed);
    const PlantConfig back = load_plant_from_string(plant_to_yaml(c), "roundtrip");
    EXPECT_EQ(first_difference(c, back), "");
    EXPECT_EQ(back.inclinometer.model, c.inclinometer.model);
    EXPECT_EQ(back.soil.material, c.soil.material);
    EXPECT_EQ(back.soil.cohesion_pa, c.soil.cohesion_pa);
  }
  EXPECT_EQ(seen.size(), 6u);
  // The label is a key of the file: a wrong value is refused by name.
  PlantConfig c = make_family_plant(3);
  std::string yaml = plant_to_yaml(c);
  const std::string key = "material: ";
  const std::size_t at = yaml.find(key);
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at + key.size(), yaml.find_first_of(" \n", at + key.size()) - at - key.size(), "peat");
  try {
    (void)load_plant_from_string(yaml, "bad");
    ADD_FAILURE() << "soil.material: peat was accepted";
  } catch (const PlantConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("soil.material"), std::string::npos) << e.what();
  }
}

// Full-duty stroke from one end to 98 % of the range.
double stroke_time(Plant& p, int j, double dir) {
  const auto lim = p.joint_limits();
  std::array<double, kJoints> pose = p.config().initial_theta_rad;
  if (j == kBoom) {
    pose[kStick] = lim.lower[kStick] + 0.15;
    pose[kBucket] = lim.upper[kBucket] - 0.2;
  } else {
    pose[kBoom] = lim.upper[kBoom] - 0.15;
  }
  pose[j] = dir > 0 ? lim.lower[j] : lim.upper[j];
  p.set_pose(pose);
  std::array<double, kJoints> d{0, 0, 0};
  d[j] = dir;
  p.set_duty(d);
  const double range = lim.upper[j] - lim.lower[j];
  for (int k = 1; k < 8000; ++k) {
    p.step();
    const double th = p.theta()[j];
    const double frac = dir > 0 ? (th - lim.lower[j]) / range : (lim.upper[j] - th) / range;
    if (frac > 0.98) return k * p.config().timestep_s;
  }
  return 1e9;
}

TEST(PlantFamily, StrokeTimesAreThoseOfTheClass) {
  // A few members across the mass range (each stroke is seconds of plant time); the published
  // ranges are the 20-30 t figures, which smaller and larger machines share within ~20 %.
  const std::array<PublishedRange, kJoints> up{published::kBoomUp, published::kStickOut,
                                               published::kBucketCurl};
  const std::array<PublishedRange, kJoints> down{published::kBoomDown, published::kStickIn,
                                                 published::kBucketDump};
  for (std::uint64_t seed : {2u, 5u, 11u}) {
    PlantConfig c = make_family_plant(seed);
    c.soil.x_min_m = 1000.0;
    Plant p(c);
    for (int j = 0; j < kJoints; ++j) {
      const double t_up = stroke_time(p, j, 1.0), t_down = stroke_time(p, j, -1.0);
      std::printf("family:%llu (%.1f t) joint %d: up %.2f s, down %.2f s\n",
                  static_cast<unsigned long long>(seed), family_operating_mass_kg(seed) / 1000.0, j, t_up,
                  t_down);
      EXPECT_GE(t_up, 0.8 * up[j].lo) << seed << " " << j;
      EXPECT_LE(t_up, 1.2 * up[j].hi) << seed << " " << j;
      EXPECT_GE(t_down, 0.8 * down[j].lo) << seed << " " << j;
      EXPECT_LE(t_down, 1.2 * down[j].hi) << seed << " " << j;
    }
  }
}

}  // namespace
}  // namespace exc::sim
