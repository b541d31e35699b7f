#include "exc/sim/plant_config.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sim_test_util.hpp"

namespace exc::sim {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Replaces the first occurrence of `from` in the ze205e text and returns the error it causes.
PlantConfigError error_after_edit(const std::string& from, const std::string& to) {
  std::string text = read_text(test::plant_file("ze205e"));
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  try {
    (void)load_plant_from_string(text, "edited.yaml");
  } catch (const PlantConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for edit " << from << " -> " << to;
  return PlantConfigError("", 0, 0, "");
}

// 1-based line of the first line containing `needle`.
int line_of(const std::string& needle) {
  std::istringstream in(read_text(test::plant_file("ze205e")));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (line.find(needle) != std::string::npos) return n;
  return -1;
}

TEST(PlantConfig, ShippedPlantsLoad) {
  const PlantConfig z = load_plant(test::plant_file("ze205e"));
  EXPECT_EQ(z.name, "ze205e");
  EXPECT_DOUBLE_EQ(z.geometry.boom_length_m, 5.746);
  EXPECT_DOUBLE_EQ(z.geometry.stick_length_m, 2.938);
  EXPECT_NEAR(z.sensors[kBoomSensor].alpha_rad, 2.1 * test::kDeg, 1e-12);
  EXPECT_EQ(z.sensors[kBucketSensor].axis, SensorAxis::kRoll);
  EXPECT_EQ(z.sensors[kBucketSensor].sign, -1);
  EXPECT_EQ(z.sensors[kCabSensor].address, 0xE5);
  EXPECT_EQ(z.cylinders[kBoom].count, 2);
  const PlantConfig x = load_plant(test::plant_file("xe75d"));
  EXPECT_EQ(x.name, "xe75d");
  EXPECT_LT(x.geometry.boom_length_m, 4.0);
}

TEST(PlantConfig, DefaultPathFindsTheSourceTree) {
  const std::string p = default_plant_path();
  EXPECT_NE(p.find("ze205e.yaml"), std::string::npos);
  EXPECT_EQ(load_plant(p).name, "ze205e");
}

TEST(PlantConfig, OutOfRangeNamesLineColumnAndRule) {
  const auto e = error_after_edit("boom_length: 5.746", "boom_length: -5.746");
  EXPECT_EQ(e.file(), "edited.yaml");
  EXPECT_EQ(e.line(), line_of("boom_length: 5.746"));
  EXPECT_EQ(e.column(), 16);
  EXPECT_NE(e.rule().find("geometry.boom_length"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("edited.yaml:"), std::string::npos);
}

TEST(PlantConfig, UnknownKeyIsAnError) {
  const auto e = error_after_edit("stick_length: 2.938", "stik_length: 2.938");
  EXPECT_EQ(e.line(), line_of("stick_length: 2.938"));
  EXPECT_NE(e.rule().find("unknown key 'stik_length'"), std::string::npos) << e.what();
}

TEST(PlantConfig, BadSensorFieldsAreErrors) {
  EXPECT_NE(error_after_edit("axis: roll", "axis: yaw").rule().find("axis"), std::string::npos);
  EXPECT_NE(error_after_edit("address: 0xE3", "address: 0xE2").rule().find("used by another"),
            std::string::npos);
  EXPECT_NE(error_after_edit("address: 0xE3", "address: zz").rule().find("J1939 source address"),
            std::string::npos);
  EXPECT_NE(error_after_edit("sign: -1", "sign: 0.5").rule().find("sign"), std::string::npos);
}

TEST(PlantConfig, RodMustBeThinnerThanBore) {
  const auto e = error_after_edit("rod: 0.100", "rod: 0.150");
  EXPECT_NE(e.rule().find("cylinders.stick.rod"), std::string::npos) << e.what();
}

TEST(PlantConfig, UnreachableStrokeIsRejected) {
  const auto e = error_after_edit("length_max: 3.23", "length_max: 4.50");
  EXPECT_NE(e.rule().find("boom cylinder"), std::string::npos) << e.what();
}

TEST(PlantConfig, SyntaxErrorAndMissingFile) {
  try {
    (void)load_plant_from_string("plant: {name: x\ngeometry: [", "broken.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(e.rule().find("YAML syntax"), std::string::npos);
  }
  EXPECT_THROW((void)load_plant("/nonexistent/plant.yaml"), PlantConfigError);
}

}  // namespace
}  // namespace exc::sim
