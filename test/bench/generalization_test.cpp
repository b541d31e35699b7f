// exc-bench generalization's aggregation: medians, the worst member and its seed, dig per soil,
// and the counting and naming of members that could not be commissioned and of tasks that did
// not finish. The commissioning failure is a real one: a family member commissioned from an
// installer's nominal file with the boom sensor's source address mistyped (a wiring error the
// commissioning must stop on, not work around).
#include <gtest/gtest.h>
#include <filesystem>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/core/machine_config.hpp"
#include "exc/sim/plant_family.hpp"

namespace exc::bench {
namespace {

double metric(const Result& r, const std::string& name) {
  for (const auto& [k, v] : r.metrics) {
    if (k == name) return v;
  }
  ADD_FAILURE() << "no metric " << name;
  return NAN;
}

/// A member's results as the experiments name their metrics (the figures given, every other
/// headline figure `base`).
PlantResults runs(std::uint64_t seed, double base,
                  const std::vector<std::pair<std::string, double>>& figures) {
  PlantResults pr;
  pr.plant = "family:" + std::to_string(seed);
  pr.machine = "commissioned.yaml";
  for (const std::string& e : generalization_experiments()) {
    Result r;
    r.experiment = e;
    for (const GenFigure& f : generalization_figures()) {
      if (f.experiment != e) continue;
      double v = base;
      for (const auto& [name, value] : figures) {
        if (name == f.metric) v = value;
      }
      r.metric(f.metric, v);
    }
    pr.results.push_back(std::move(r));
  }
  return pr;
}

std::string real_commission_failure() {
  const sim::PlantConfig plant = sim::make_family_plant(1000);
  const std::string base_file = find_machine_file("ze205e");
  EXPECT_FALSE(base_file.empty());
  core::MachineConfig nominal = installer_nominal(plant, core::load_machine_config(base_file));
  // The boom sensor's address typed one off: nothing on the bus answers to it.
  nominal.sensors.sensor[0].source_address = static_cast<std::uint8_t>(plant.sensors[3].address + 8);
  try {
    (void)commission(plant, nominal, 42);
  } catch (const std::exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "commissioning with a mistyped sensor address succeeded";
  return "";
}

TEST(Generalization, CountsAndNamesFailuresAndJudgesTheRest) {
  const std::string why = real_commission_failure();
  ASSERT_FALSE(why.empty());
  std::printf("commissioning with a mistyped address: %s\n", why.c_str());
  EXPECT_NE(why.find("commission"), std::string::npos) << why;

  std::vector<GenPlant> plants(4);
  plants[0].seed = 1000;  // good, loam
  plants[0].soil = "loam";
  plants[0].commission_motion_s = 300.0;
  plants[0].runs = runs(1000, 0.01,
                        {{"line_horizontal_max_tip_error_m", 0.030},
                         {"dig_bucket_fill_fraction", 0.95},
                         {"dig_cycle_time_s", 10.0}});
  plants[1].seed = 1001;  // could not be commissioned
  plants[1].soil = "sand_gravel";
  plants[1].commission_failure = why;
  plants[2].seed = 1002;  // dig threw, grade did not finish
  plants[2].soil = "stiff_clay";
  plants[2].commission_motion_s = 500.0;
  plants[2].runs =
      runs(1002, 0.02, {{"line_horizontal_max_tip_error_m", 0.050}, {"grade_rms_deviation_m", NAN}});
  plants[2].runs.results.erase(std::remove_if(plants[2].runs.results.begin(), plants[2].runs.results.end(),
                                              [](const Result& r) { return r.experiment == "dig"; }),
                               plants[2].runs.results.end());
  plants[2].runs.failed.push_back("dig: dig: the daemon did not engage");
  plants[3].seed = 1003;  // good, loam, the lowest fill
  plants[3].soil = "loam";
  plants[3].commission_motion_s = 400.0;
  plants[3].timing_refusal = "boom positive: the valve model does not explain the data";
  plants[3].runs = runs(1003, 0.015,
                        {{"line_horizontal_max_tip_error_m", 0.040},
                         {"dig_bucket_fill_fraction", 0.70},
                         {"dig_cycle_time_s", 14.0}});

  const Result r = summarize_generalization(plants, "test seeds");
  EXPECT_EQ(metric(r, "gen_plants"), 4);
  EXPECT_EQ(metric(r, "gen_commission_failures"), 1);
  EXPECT_EQ(metric(r, "gen_task_failures"), 2);
  // A refused timing fit is counted and named, and its member's figures still count (nominal timing).
  EXPECT_EQ(metric(r, "gen_timing_fit_refusals"), 1);
  // Over the three commissioned members; the worst is the largest error, with its seed.
  EXPECT_DOUBLE_EQ(metric(r, "gen_line_horizontal_max_tip_error_m_median"), 0.040);
  EXPECT_DOUBLE_EQ(metric(r, "gen_line_horizontal_max_tip_error_m_worst"), 0.050);
  EXPECT_EQ(metric(r, "gen_line_horizontal_max_tip_error_m_worst_seed"), 1002);
  // The grade that did not finish is left out of the figures (and named), not counted as 0.
  EXPECT_DOUBLE_EQ(metric(r, "gen_grade_rms_deviation_m_median"), 0.0125);
  EXPECT_DOUBLE_EQ(metric(r, "gen_grade_rms_deviation_m_worst"), 0.015);
  EXPECT_EQ(metric(r, "gen_grade_rms_deviation_m_worst_seed"), 1003);
  // Fill: the worst is the lowest; per soil only that soil's members.
  EXPECT_DOUBLE_EQ(metric(r, "gen_dig_bucket_fill_fraction_worst"), 0.70);
  EXPECT_EQ(metric(r, "gen_dig_bucket_fill_fraction_worst_seed"), 1003);
  EXPECT_DOUBLE_EQ(metric(r, "gen_dig_cycle_time_s_worst"), 14.0);
  EXPECT_DOUBLE_EQ(metric(r, "gen_dig_bucket_fill_fraction_loam_median"), 0.825);
  EXPECT_DOUBLE_EQ(metric(r, "gen_dig_cycle_time_s_loam_worst"), 14.0);
  EXPECT_TRUE(
      std::isnan(metric(r, "gen_dig_cycle_time_s_stiff_clay_median")));  // its only member's dig failed
  EXPECT_TRUE(std::isnan(metric(r, "gen_dig_cycle_time_s_sand_gravel_worst")));  // not commissioned
  EXPECT_DOUBLE_EQ(metric(r, "gen_commission_motion_s_median"), 400.0);
  EXPECT_DOUBLE_EQ(metric(r, "gen_commission_motion_s_worst"), 500.0);
  EXPECT_EQ(metric(r, "gen_commission_motion_s_worst_seed"), 1002);

  // Named in the failures table: seed, what, reason.
  ASSERT_EQ(r.tables.size(), 3u);
  const Table& failures = r.tables.back();
  ASSERT_EQ(failures.rows.size(), 4u);  // the commissioning, the dig, the grade, the timing refusal
  EXPECT_EQ(failures.rows[0][0], "1001");
  EXPECT_EQ(failures.rows[0][1], "commissioning");
  EXPECT_EQ(failures.rows[0][2], why);
  bool dig = false, grade = false, timing = false;
  for (const auto& row : failures.rows) {
    timing = timing || (row[0] == "1003" && row[1].find("valve timing") != std::string::npos &&
                        row[2].find("does not explain") != std::string::npos);
    dig = dig || (row[0] == "1002" && row[1] == "dig" && row[2].find("did not engage") != std::string::npos);
    grade = grade || (row[0] == "1002" && row[1] == "grade" &&
                      row[2].find("grade_rms_deviation_m") != std::string::npos);
  }
  EXPECT_TRUE(dig);
  EXPECT_TRUE(timing);
  EXPECT_TRUE(grade);

  // And in the JSON's per-plant array.
  const auto j = nlohmann::json::parse(result_json(r));
  ASSERT_EQ(j["plants"].size(), 4u);
  EXPECT_EQ(j["plants"][1]["seed"], 1001);
  EXPECT_FALSE(j["plants"][1]["commissioned"].get<bool>());
  EXPECT_EQ(j["plants"][1]["commission_failure"], why);
  EXPECT_EQ(j["plants"][2]["task_failures"].size(), 2u);
  EXPECT_TRUE(j["plants"][2]["metrics"]["grade_rms_deviation_m"].is_null());
  EXPECT_DOUBLE_EQ(j["plants"][3]["metrics"]["dig_bucket_fill_fraction"].get<double>(), 0.70);
  EXPECT_EQ(j["metrics"]["gen_task_failures"], 2);
}

TEST(Generalization, EveryHeadlineFigureHasItsMetrics) {
  const std::vector<std::string> names = {"grade_rms_deviation_m",
                                          "grade_max_deviation_m",
                                          "line_horizontal_max_tip_error_m",
                                          "line_vertical_max_tip_error_m",
                                          "letters_max_tip_error_m",
                                          "rectangle_mean_tip_error_m",
                                          "ffpid_boom_mean_abs_error_steps_rad_s",
                                          "ffpid_stick_mean_abs_error_steps_rad_s",
                                          "ffpid_bucket_mean_abs_error_steps_rad_s",
                                          "ffpid_boom_mean_abs_error_periodic_rad_s",
                                          "ffpid_stick_mean_abs_error_periodic_rad_s",
                                          "ffpid_bucket_mean_abs_error_periodic_rad_s",
                                          "bucket_lock_slow_mean_error_deg",
                                          "bucket_lock_fast_mean_error_deg",
                                          "dig_cycle_time_s",
                                          "dig_bucket_fill_fraction",
                                          "pwm_error_p95",
                                          "l1_error_m",
                                          "l2_error_m",
                                          "tip_error_mean_m"};
  std::vector<GenPlant> plants(1);
  plants[0].seed = 5;
  plants[0].soil = "loam";
  plants[0].runs = runs(5, 0.01, {});
  const Result r = summarize_generalization(plants, "");
  for (const std::string& n : names) {
    for (const char* suffix : {"_median", "_worst", "_worst_seed"}) {
      bool found = false;
      for (const auto& [k, v] : r.metrics) found = found || k == "gen_" + n + suffix;
      EXPECT_TRUE(found) << "gen_" << n << suffix;
    }
  }
  EXPECT_EQ(metric(r, "gen_task_failures"), 0);
}

}  // namespace
}  // namespace exc::bench

namespace exc::bench {
namespace {

TEST(BenchOutput, CommittedFilesNameNoPathOfTheMachineThatRanTheBench) {
  const std::string tmp = std::filesystem::temp_directory_path().string();
  const std::string cwd = std::filesystem::current_path().string();
  const std::string text = "plant " + cwd + "/sim/plants/ze205e.yaml, machine " + tmp +
                           "/excavatord-commission/0123.yaml; elsewhere /opt/x.yaml";
  const std::string out = portable_paths(text);
  EXPECT_EQ(out.find(cwd + "/"), std::string::npos) << out;
  EXPECT_EQ(out.find(tmp + "/"), std::string::npos) << out;
  EXPECT_NE(out.find("plant sim/plants/ze205e.yaml"), std::string::npos) << out;
  EXPECT_NE(out.find("machine $TMPDIR/excavatord-commission/0123.yaml"), std::string::npos) << out;
  EXPECT_NE(out.find("/opt/x.yaml"), std::string::npos) << out;  // not the checkout's: as it was
}

}  // namespace
}  // namespace exc::bench

namespace exc::bench {
namespace {

TEST(Generalization, ShowsEachFiguresBoundItsMedianAndTheMedianOfFigureOverBound) {
  // Three members: the stick steps 0.05 / 0.06 / 0.09 against bounds 0.025 / 0.01 / none (timing
  // not identified); the grade names its bound as none (null) everywhere; fill names none at all.
  const std::array<double, 3> figure{0.05, 0.06, 0.09}, bound{0.025, 0.01, NAN};
  std::vector<GenPlant> plants(3);
  for (std::size_t i = 0; i < 3; ++i) {
    plants[i].seed = 2000 + i;
    plants[i].soil = "loam";
    plants[i].commission_motion_s = 300.0;
    plants[i].runs = runs(plants[i].seed, 0.02, {{"ffpid_stick_mean_abs_error_steps_rad_s", figure[i]}});
    for (Result& r : plants[i].runs.results) {
      if (r.experiment == "velocity") r.metric("ffpid_stick_mean_abs_error_steps_rad_s_bound", bound[i]);
      if (r.experiment == "grade") r.metric("grade_rms_deviation_m_bound", NAN);
    }
  }
  const Result r = summarize_generalization(plants, "test seeds");
  // Bounds over the members that have one: median of {0.025, 0.01}; ratios {2, 6}: median 4.
  EXPECT_NEAR(metric(r, "gen_ffpid_stick_mean_abs_error_steps_rad_s_bound_median"), 0.0175, 1e-12);
  EXPECT_NEAR(metric(r, "gen_ffpid_stick_mean_abs_error_steps_rad_s_over_bound_median"), 4.0, 1e-12);
  EXPECT_TRUE(std::isnan(metric(r, "gen_grade_rms_deviation_m_bound_median")));
  for (const auto& [k, v] : r.metrics) EXPECT_NE(k, "gen_dig_bucket_fill_fraction_bound_median");
  // The figures' own metrics are unchanged by it.
  EXPECT_NEAR(metric(r, "gen_ffpid_stick_mean_abs_error_steps_rad_s_median"), 0.06, 1e-12);
  // The tables say it: "none" for the grade, the median ratio for the stick; each member's JSON too.
  bool stick_row = false, grade_row = false;
  for (const std::vector<std::string>& row : r.tables[0].rows) {
    if (row[0].find("`ffpid_stick_mean_abs_error_steps_rad_s`") == 0) {
      stick_row = true;
      EXPECT_EQ(row[6], "0.0175");
      EXPECT_EQ(row[7], "4.0");
    }
    if (row[0].find("`grade_rms_deviation_m`") == 0) {
      grade_row = true;
      EXPECT_EQ(row[6], "none");
    }
  }
  EXPECT_TRUE(stick_row && grade_row);
  std::string plants_json;
  for (const auto& [k, v] : r.json_sections)
    if (k == "plants") plants_json = v;
  const nlohmann::json j = nlohmann::json::parse(plants_json);
  EXPECT_NEAR(j[0]["bounds"]["ffpid_stick_mean_abs_error_steps_rad_s_bound"].get<double>(), 0.025, 1e-12);
  EXPECT_TRUE(j[2]["bounds"]["ffpid_stick_mean_abs_error_steps_rad_s_bound"].is_null());
}

}  // namespace
}  // namespace exc::bench

namespace exc::bench {
namespace {

TEST(ResultsMarkdown, TheGoalsTableShowsEachPlantsBoundBesideTheFigure) {
  Result v;
  v.experiment = "velocity";
  v.metric("ffpid_stick_mean_abs_error_steps_rad_s", 0.045);
  v.metric("ffpid_stick_mean_abs_error_steps_rad_s_bound", 0.0165);
  v.metric("ffpid_boom_mean_abs_error_steps_rad_s", 0.053);  // no bound named
  Result b;
  b.experiment = "bucket_lock";
  b.metric("bucket_lock_slow_mean_error_deg", 0.42);
  b.metric("bucket_lock_slow_mean_error_deg_bound", NAN);
  PlantResults p;
  p.plant = "ze205e";
  p.machine = "commissioned.yaml";
  p.results = {v, b};
  const std::string md = results_markdown(p.results, Options{}, 1.0, {p});
  EXPECT_NE(md.find("0.0450 (**missed**); bound 0.0165 (2.7x)"), std::string::npos) << md;
  EXPECT_NE(md.find("0.420 (met); bound none"), std::string::npos) << md;
  EXPECT_NE(md.find("0.0530 (**missed**) |"), std::string::npos) << md;
}

}  // namespace
}  // namespace exc::bench
