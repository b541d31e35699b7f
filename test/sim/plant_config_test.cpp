#include "exc/sim/plant_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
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
  return PlantConfigError("", 0, 0, "", "");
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
  EXPECT_EQ(z.description, "Zoomlion ZE205E-10 (25 t), true geometry after the paper's calibration");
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
  const auto e = error_after_edit("boom_length_m: 5.746", "boom_length_m: -5.746");
  EXPECT_EQ(e.file(), "edited.yaml");
  EXPECT_EQ(e.line(), line_of("boom_length_m: 5.746"));
  EXPECT_EQ(e.column(), 18);
  EXPECT_EQ(e.key_path(), "geometry.boom_length_m");
  EXPECT_EQ(e.rule(), "must be in [0.5, 20] m (got -5.746)");
  EXPECT_EQ(std::string(e.what()), "edited.yaml:" + std::to_string(e.line()) +
                                       ":18: geometry.boom_length_m: must be in [0.5, 20] m (got -5.746)");
}

TEST(PlantConfig, UnknownKeyIsAnError) {
  const auto e = error_after_edit("stick_length_m: 2.938", "stik_length_m: 2.938");
  EXPECT_EQ(e.line(), line_of("stick_length_m: 2.938"));
  EXPECT_EQ(e.key_path(), "geometry.stick_length_m");
  EXPECT_NE(e.rule().find("unknown key 'stik_length_m'"), std::string::npos) << e.what();
  // A key nothing resembles is refused as unknown where it stands.
  const auto u = error_after_edit("stick_length_m: 2.938", "stick_length_m: 2.938\n  colour: yellow");
  EXPECT_EQ(u.key_path(), "geometry.colour");
  EXPECT_EQ(u.line(), line_of("stick_length_m: 2.938") + 1);
  EXPECT_NE(u.rule().find("unknown key (expected one of: boom_foot_world_m"), std::string::npos) << u.what();
}

TEST(PlantConfig, BadSensorFieldsAreErrors) {
  const auto axis = error_after_edit("axis: roll", "axis: yaw");
  EXPECT_EQ(axis.key_path(), "sensors.bucket.axis");
  EXPECT_EQ(axis.rule(), "must be one of: pitch, roll (got \"yaw\")");
  const auto dup = error_after_edit("address: 0xE3", "address: 0xE2");
  EXPECT_EQ(dup.key_path(), "sensors.stick.address");
  EXPECT_EQ(dup.line(), line_of("address: 0xE3"));
  EXPECT_NE(dup.rule().find("already used by sensors.boom"), std::string::npos) << dup.what();
  EXPECT_NE(error_after_edit("address: 0xE3", "address: zz").rule().find("expected an integer"),
            std::string::npos);
  EXPECT_NE(error_after_edit("address: 0xE3", "address: 254").rule().find("J1939 source address"),
            std::string::npos);
  EXPECT_NE(error_after_edit("sign: -1", "sign: 0.5").rule().find("expected an integer"), std::string::npos);
}

TEST(PlantConfig, RodMustBeThinnerThanBore) {
  const auto e = error_after_edit("rod_m: 0.100", "rod_m: 0.150");
  EXPECT_EQ(e.key_path(), "cylinders.stick.rod_m") << e.what();
  EXPECT_EQ(e.line(), line_of("rod_m: 0.100"));
}

TEST(PlantConfig, PortValveKeysLoadAndBadValuesAreNamed) {
  const PlantConfig c = load_plant(test::plant_file("ze205e"));
  EXPECT_DOUBLE_EQ(c.hydraulics.port_relief_ratio, 1.08);
  EXPECT_DOUBLE_EQ(c.hydraulics.makeup_cracking_pa, 0.03e6);
  auto e = error_after_edit("port_relief_ratio: 1.08", "port_relief_ratio: 0.95");
  EXPECT_EQ(e.key_path(), "hydraulics.port_relief_ratio") << e.what();
  EXPECT_EQ(e.line(), line_of("port_relief_ratio: 1.08"));
  e = error_after_edit("makeup_cracking_pa: 0.03e6", "makeup_cracking_pa: 0.25e6");
  EXPECT_EQ(e.key_path(), "hydraulics.makeup_cracking_pa") << e.what();
  // A make-up check that opens only below 0 Pa gauge never opens before the oil cavitates.
  e = error_after_edit("tank_pressure_pa: 0.2e6", "tank_pressure_pa: 0.02e6");
  EXPECT_EQ(e.key_path(), "hydraulics.makeup_cracking_pa") << e.what();
}

TEST(PlantConfig, UnreachableStrokeIsRejected) {
  const auto e = error_after_edit("length_max_m: 3.23", "length_max_m: 4.50");
  EXPECT_NE(e.rule().find("boom cylinder"), std::string::npos) << e.what();
}

TEST(PlantConfig, SyntaxErrorAndMissingFile) {
  try {
    (void)load_plant_from_string("plant: {name: x\ngeometry: [", "broken.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_GT(e.line(), 0);
    EXPECT_EQ(e.key_path(), "(syntax)");
    EXPECT_NE(e.rule().find("not valid YAML"), std::string::npos);
  }
  try {
    (void)load_plant("/nonexistent/plant.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/plant.yaml: (no position): (file): cannot be read: No such file or directory");
  }
}

// ---- the strictness of the one engine, on plant files ----------------------------------------

TEST(PlantConfig, DoubledSignIsRefused) {
  const auto e = error_after_edit("sign: -1", "sign: --1");
  EXPECT_EQ(e.key_path(), "sensors.bucket.sign");
  EXPECT_EQ(e.line(), line_of("sign: -1"));
  EXPECT_NE(e.rule().find("expected an integer"), std::string::npos) << e.what();
}

TEST(PlantConfig, DuplicateKeyIsRefused) {
  // yaml-cpp would keep the first boom_length_m and never look at the second.
  const auto e = error_after_edit("stick_length_m: 2.938", "boom_length_m: 99\n  stick_length_m: 2.938");
  EXPECT_EQ(e.key_path(), "geometry.boom_length_m");
  EXPECT_EQ(e.line(), line_of("boom_length_m: 5.746") + 1);
  EXPECT_NE(e.rule().find("duplicate key (first at line " + std::to_string(line_of("boom_length_m: 5.746"))),
            std::string::npos)
      << e.what();
}

TEST(PlantConfig, QuotedNumberIsAString) {
  const auto e = error_after_edit("boom_length_m: 5.746", "boom_length_m: \"5.746\"");
  EXPECT_EQ(e.key_path(), "geometry.boom_length_m");
  EXPECT_NE(e.rule().find("expected a number, got the quoted string"), std::string::npos) << e.what();
}

TEST(PlantConfig, IntegersMustBeIntegers) {
  const auto sub = error_after_edit("hydraulic_substeps: 4", "hydraulic_substeps: 1.5");
  EXPECT_EQ(sub.key_path(), "simulation.hydraulic_substeps");
  EXPECT_NE(sub.rule().find("expected an integer, got \"1.5\""), std::string::npos) << sub.what();
  const auto cnt = error_after_edit("count: 2", "count: 2.0");
  EXPECT_EQ(cnt.key_path(), "cylinders.boom.count");
  const auto octal = error_after_edit("address: 0xE3", "address: 010");
  EXPECT_EQ(octal.key_path(), "sensors.stick.address");
  EXPECT_NE(octal.rule().find("leading zero"), std::string::npos) << octal.what();
  // Hex is documented for addresses only.
  const auto hex = error_after_edit("hydraulic_substeps: 4", "hydraulic_substeps: 0x4");
  EXPECT_NE(hex.rule().find("hexadecimal is not allowed"), std::string::npos) << hex.what();
  // Decimal addresses are fine.
  std::string text = read_text(test::plant_file("ze205e"));
  text.replace(text.find("address: 0xE3"), 13, "address: 227");
  EXPECT_EQ(load_plant_from_string(text, "dec.yaml").sensors[kStickSensor].address, 227);
}

TEST(PlantConfig, NanInfinityAndSecondDocumentAreRefused) {
  EXPECT_NE(error_after_edit("boom_length_m: 5.746", "boom_length_m: .nan").rule().find("finite"),
            std::string::npos);
  EXPECT_NE(error_after_edit("boom_length_m: 5.746", "boom_length_m: -.inf").rule().find("finite"),
            std::string::npos);
  std::string text = read_text(test::plant_file("ze205e")) + "\n---\nplant: {name: other}\n";
  try {
    (void)load_plant_from_string(text, "two.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_EQ(e.key_path(), "(document)");
    EXPECT_EQ(e.rule(), "more than one YAML document");
    EXPECT_GT(e.line(), 0);
  }
}

TEST(PlantConfig, AliasesAndDeepNestingAreRefusedBeforeAnyWalk) {
  // A billion-laughs alias bomb: refused at the first anchor, in one linear scan.
  std::string bomb = "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (char c = 'b'; c <= 'z'; ++c) {
    const char prev = static_cast<char>(c - 1);
    bomb += std::string(1, c) + ": &" + c + " [";
    for (int k = 0; k < 10; ++k) bomb += std::string(k ? ", *" : "*") + prev;
    bomb += "]\n";
  }
  try {
    (void)load_plant_from_string(bomb, "bomb.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.key_path(), "(document)");
    EXPECT_NE(e.rule().find("anchors and aliases"), std::string::npos) << e.what();
  }
  try {
    (void)load_plant_from_string("geometry: {boom_foot_world_m: [[[[1]]]]}\n", "deep.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_NE(e.rule().find("nested 5 levels deep"), std::string::npos) << e.what();
  }
}

TEST(PlantConfig, EmptyAndDirectoryAreRefused) {
  try {
    (void)load_plant_from_string("# only a comment\n", "empty.yaml");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "empty.yaml: (no position): (document): file is empty (expected a mapping of plant file settings)");
  }
  try {
    (void)load_plant(EXC_SOURCE_DIR "/sim/plants");
    FAIL();
  } catch (const PlantConfigError& e) {
    EXPECT_EQ(e.key_path(), "(file)");
    EXPECT_NE(e.rule().find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(PlantConfig, OptionalKeysKeepTheStructDefaults) {
  std::string text = read_text(test::plant_file("ze205e"));
  text.erase(text.find("inclinometer:"), text.find("soil:") - text.find("inclinometer:"));
  const PlantConfig p = load_plant_from_string(text, "no_inclinometer.yaml");
  EXPECT_EQ(p.inclinometer.rate_hz, InclinometerConfig{}.rate_hz);
  EXPECT_EQ(p.inclinometer.lpf_hz, InclinometerConfig{}.lpf_hz);
}

TEST(PlantConfig, SaveThenLoadIsExactAndKeepsABackup) {
  const std::string dir = testing::TempDir() + "/exc_plant_save";
  std::filesystem::create_directories(dir);
  const std::string file = dir + "/ze205e.yaml";
  for (const char* name : {"ze205e", "xe75d"}) {
    const PlantConfig original = load_plant(test::plant_file(name));
    save_plant(original, file);
    const PlantConfig back = load_plant(file);
    EXPECT_EQ(first_difference(original, back), "") << name;
    EXPECT_EQ(back.sensors[kBoomSensor].alpha_rad, original.sensors[kBoomSensor].alpha_rad);
    EXPECT_EQ(back.sensors[kBoomSensor].phase_s, original.sensors[kBoomSensor].phase_s);
  }
  EXPECT_TRUE(std::filesystem::exists(file + ".bak"));
  EXPECT_EQ(load_plant(file + ".bak").name, "ze205e");
  // The written text names its units and is commented.
  const std::string text = read_text(file);
  EXPECT_NE(text.find("boom_length_m: "), std::string::npos);
  EXPECT_NE(text.find("  # "), std::string::npos);
  // An invalid plant is never written.
  PlantConfig bad = load_plant(test::plant_file("ze205e"));
  bad.cylinders[kStick].rod_m = 1.0;
  EXPECT_THROW(save_plant(bad, file), PlantConfigError);
  EXPECT_EQ(load_plant(file).name, "xe75d");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exc::sim
