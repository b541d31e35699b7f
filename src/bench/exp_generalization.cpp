// exc-bench generalization: the headline figures on members of the plant family nobody tuned for.
// bench_main.cpp commissions each member from its installer's nominal file and runs the headline
// experiments on it (run_on_plant, the same path as `exc-bench all --plants`); this file names the
// figures with their goals and turns the members' results into the median and the worst figure,
// per figure and for dig per soil, counting and naming every member that could not be
// commissioned and every task that did not finish. Nothing here is skipped quietly: a figure a
// member did not deliver is missing from its median and worst, and the member is named for it.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "bounds.hpp"

namespace exc::bench {
namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

/// The figure of `metric` in the result of `experiment` among `runs` (NaN when none, or null).
double figure_of(const PlantResults& runs, const std::string& experiment, const std::string& metric) {
  for (const Result& r : runs.results) {
    if (r.experiment != experiment) continue;
    double v = kNone;
    for (const auto& [name, value] : r.metrics) {
      if (name == metric) v = value;  // the last value recorded, as the JSON keeps it
    }
    return v;
  }
  return kNone;
}

double paper_of(const std::vector<GenPlant>& plants, const GenFigure& f) {
  for (const GenPlant& p : plants) {
    for (const Result& r : p.runs.results) {
      if (r.experiment != f.experiment) continue;
      for (const auto& [name, value] : r.paper) {
        if (name == f.metric && std::isfinite(value)) return value;
      }
    }
  }
  return f.paper;
}

/// Whether any member's `experiment` reports `metric` (a bound the experiment names, even as null).
bool reported(const std::vector<GenPlant>& plants, const std::string& experiment, const std::string& metric) {
  for (const GenPlant& p : plants)
    for (const Result& r : p.runs.results) {
      if (r.experiment != experiment) continue;
      for (const auto& [name, value] : r.metrics)
        if (name == metric) return true;
    }
  return false;
}

/// figure / bound where both are finite and the bound positive (NaN otherwise).
double over_bound(double figure, double bound) {
  return std::isfinite(figure) && std::isfinite(bound) && bound > 0.0 ? figure / bound : kNone;
}

/// An experiment's failure on one member ("" when it ran and gave every headline figure).
std::string task_failure(const PlantResults& runs, const std::string& experiment) {
  const std::string prefix = experiment + ": ";
  for (const std::string& f : runs.failed) {
    if (f.rfind(prefix, 0) == 0) return f.substr(prefix.size());
  }
  bool ran = false;
  for (const Result& r : runs.results) ran = ran || r.experiment == experiment;
  if (!ran) return "not run";
  std::string missing;
  for (const GenFigure& f : generalization_figures()) {
    if (f.experiment != experiment || std::isfinite(figure_of(runs, experiment, f.metric))) continue;
    missing += (missing.empty() ? "" : ", ") + f.metric;
  }
  return missing.empty() ? "" : "did not finish (no " + missing + ")";
}

std::string cell(double v) {
  if (!std::isfinite(v)) return "n/a";
  const double a = std::abs(v);
  return fmt(v, a < 0.1 ? 4 : a < 10 ? 3 : 1);
}

std::string verdict(double v, double goal, bool at_most) {
  if (!std::isfinite(v)) return "n/a";
  if (!std::isfinite(goal)) return cell(v);
  return cell(v) + ((at_most ? v <= goal : v >= goal) ? " (met)" : " (**missed**)");
}

std::string bound(double goal, bool at_most) {
  return std::isfinite(goal) ? std::string(at_most ? "<= " : ">= ") + cell(goal) : "-";
}

using Values = std::vector<std::pair<std::uint64_t, double>>;

// The lower bound beside a figure (bounds.hpp: `<metric>_bound` of each member's experiment):
// its median over the members, and the median of each member's figure / its own bound. `bounds`
// empty: the experiment names no bound for the figure; all NaN: it has none (null).
//
// One figure's row of the summary table and its gen_ metrics (a function of its own: every figure,
// the dig's per soil and commissioning's go through it alike).
void add_figure(Result& r, Table& t, std::size_t n_plants, const std::string& name, const std::string& label,
                const GenStat& s, bool at_most, double goal_median, double goal_worst, double paper,
                const Values& bounds = {}, const Values& ratios = {}) {
  r.metric("gen_" + name + "_median", s.median);
  r.metric("gen_" + name + "_worst", s.worst);
  r.metric("gen_" + name + "_worst_seed", s.n > 0 ? static_cast<double>(s.worst_seed) : kNone);
  std::string bound_cell = "-", ratio_cell = "-";
  if (!bounds.empty()) {
    const GenStat b = gen_stat(bounds, true), q = gen_stat(ratios, true);
    r.metric("gen_" + name + "_bound_median", b.median);
    r.metric("gen_" + name + "_over_bound_median", q.median);
    bound_cell = b.n > 0 ? fmt_bound(b.median) : "none";
    ratio_cell = q.n > 0 ? fmt_ratio(q.median, 1.0) : (b.n > 0 ? "n/a" : "none");
  }
  t.rows.push_back(
      {label, verdict(s.median, goal_median, at_most), bound(goal_median, at_most),
       s.n > 0 ? verdict(s.worst, goal_worst, at_most) + " (" + std::to_string(s.worst_seed) + ")" : "n/a",
       bound(goal_worst, at_most), std::isfinite(paper) ? cell(paper) : "-", bound_cell, ratio_cell,
       std::to_string(s.n) + " of " + std::to_string(n_plants)});
}

// A figure's members' bounds and figure / bound, when its experiment names a bound.
void bounds_of(const std::vector<GenPlant>& plants, const std::string& experiment, const std::string& metric,
               const std::string& soil, Values& bounds, Values& ratios) {
  if (!reported(plants, experiment, metric + "_bound")) return;
  for (const GenPlant& p : plants) {
    if (!soil.empty() && p.soil != soil) continue;
    const double b = figure_of(p.runs, experiment, metric + "_bound");
    bounds.emplace_back(p.seed, b);
    ratios.emplace_back(p.seed, over_bound(figure_of(p.runs, experiment, metric), b));
  }
}

/// The members that failed, and how many of each kind.
struct Failures {
  Table table;
  int commission = 0, task = 0, timing_refusals = 0;
};

// Who could not be commissioned, whose valve timing was refused, which task did not finish.
Failures count_failures(const std::vector<GenPlant>& plants) {
  Failures f;
  auto& [failures, commission_failures, task_failures, timing_refusals] = f;
  failures.header = {"seed", "what", "reason"};
  for (const GenPlant& p : plants) {
    if (!p.commission_failure.empty()) {
      ++commission_failures;
      failures.rows.push_back({std::to_string(p.seed), "commissioning", p.commission_failure});
      continue;
    }
    if (!p.timing_refusal.empty()) {
      ++timing_refusals;
      failures.rows.push_back({std::to_string(p.seed), "valve timing (nominal kept)", p.timing_refusal});
    }
    for (const std::string& e : generalization_experiments()) {
      const std::string why = task_failure(p.runs, e);
      if (why.empty()) continue;
      ++task_failures;
      failures.rows.push_back({std::to_string(p.seed), e, why});
    }
  }
  return f;
}

// The summary: median and worst of every figure against its goals, with its bound.
Table summary_table(Result& r, const std::vector<GenPlant>& plants, const Failures& fl) {
  const int commission_failures = fl.commission, task_failures = fl.task;
  Table t;
  t.header = {"figure (experiment)",
              "median",
              "goal (median)",
              "worst (seed)",
              "goal (worst)",
              "paper",
              "bound (median)",
              "figure / bound (median)",
              "plants"};
  for (const GenFigure& f : generalization_figures()) {
    Values values, bounds, ratios;
    for (const GenPlant& p : plants) values.emplace_back(p.seed, figure_of(p.runs, f.experiment, f.metric));
    bounds_of(plants, f.experiment, f.metric, "", bounds, ratios);
    add_figure(r, t, plants.size(), f.metric, "`" + f.metric + "` (" + f.experiment + ")",
               gen_stat(values, f.at_most), f.at_most, f.goal_median, f.goal_worst, paper_of(plants, f),
               bounds, ratios);
  }
  // Dig per soil: the fill goals differ by soil (loam >= 0.9, the others >= 0.8; worst 0.75).
  for (const std::string& soil : generalization_soils()) {
    for (const bool fill : {false, true}) {
      const std::string metric = fill ? "dig_bucket_fill_fraction" : "dig_cycle_time_s";
      Values values, bounds, ratios;
      for (const GenPlant& p : plants) {
        if (p.soil == soil) values.emplace_back(p.seed, figure_of(p.runs, "dig", metric));
      }
      bounds_of(plants, "dig", metric, soil, bounds, ratios);
      const double goal_median = fill ? (soil == "loam" ? 0.9 : 0.8) : 11.0;
      const double goal_worst = fill ? 0.75 : 13.0;
      add_figure(r, t, plants.size(), metric + "_" + soil, "`" + metric + "` (dig, " + soil + ")",
                 gen_stat(values, !fill), !fill, goal_median, goal_worst, fill ? kNone : 12.0, bounds,
                 ratios);
    }
  }
  {
    std::vector<std::pair<std::uint64_t, double>> values;
    for (const GenPlant& p : plants) values.emplace_back(p.seed, p.commission_motion_s);
    add_figure(r, t, plants.size(), "commission_motion_s",
               "commissioning, daemon time of the three procedures [s]", gen_stat(values, true), true, 600.0,
               900.0, kNone);
  }
  t.rows.push_back({"commissioning that failed", std::to_string(commission_failures), "0", "", "0", "-",
                    std::to_string(plants.size())});
  t.rows.push_back({"tasks that did not finish", std::to_string(task_failures), "0", "", "0", "-",
                    std::to_string(plants.size())});
  return t;
}

// Every member's figures, one column each (the JSON's "plants" array has the same).
Table per_member_table(const std::vector<GenPlant>& plants) {
  Table per;
  per.header = {"figure"};
  for (const GenPlant& p : plants) per.header.push_back(std::to_string(p.seed));
  auto row = [&](const std::string& label, auto value) {
    std::vector<std::string> cells{label};
    for (const GenPlant& p : plants) cells.push_back(value(p));
    per.rows.push_back(std::move(cells));
  };
  row("mass [t]", [](const GenPlant& p) { return fmt(p.mass_kg / 1000.0, 1); });
  row("inclinometer", [](const GenPlant& p) { return p.sensor; });
  row("soil", [](const GenPlant& p) { return p.soil; });
  row("commissioning [s]", [](const GenPlant& p) {
    return p.commission_failure.empty() ? fmt(p.commission_motion_s, 0) : std::string("**failed**");
  });
  for (const GenFigure& f : generalization_figures()) {
    row("`" + f.metric + "`",
        [&](const GenPlant& p) { return cell(figure_of(p.runs, f.experiment, f.metric)); });
    if (!reported(plants, f.experiment, f.metric + "_bound")) continue;
    row("bound (figure / bound)", [&](const GenPlant& p) {
      const double b = figure_of(p.runs, f.experiment, f.metric + "_bound");
      const double q = over_bound(figure_of(p.runs, f.experiment, f.metric), b);
      if (!std::isfinite(b)) return std::string(p.runs.results.empty() ? "n/a" : "none");
      return fmt_bound(b) + (std::isfinite(q) ? " (" + fmt_ratio(q, 1.0) + ")" : "");
    });
  }
  return per;
}

// The JSON's "plants" array: every member's figures, bounds and failures.
std::string plants_json(const std::vector<GenPlant>& plants) {
  nlohmann::ordered_json array = nlohmann::ordered_json::array();
  for (const GenPlant& p : plants) {
    nlohmann::ordered_json j;
    j["seed"] = p.seed;
    j["plant"] = "family:" + std::to_string(p.seed);
    j["mass_kg"] =
        std::isfinite(p.mass_kg) ? nlohmann::ordered_json(p.mass_kg) : nlohmann::ordered_json(nullptr);
    j["inclinometer"] = p.sensor;
    j["soil"] = p.soil;
    j["machine"] = p.runs.machine;
    j["commissioned"] = p.commission_failure.empty();
    j["commission_failure"] = p.commission_failure;
    j["commission_motion_s"] =
        std::isfinite(p.commission_motion_s) ? nlohmann::ordered_json(p.commission_motion_s) : nullptr;
    nlohmann::ordered_json m = nlohmann::ordered_json::object();
    for (const GenFigure& f : generalization_figures()) {
      const double v = figure_of(p.runs, f.experiment, f.metric);
      m[f.metric] = std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
    }
    j["metrics"] = std::move(m);
    nlohmann::ordered_json b = nlohmann::ordered_json::object();  // `<metric>_bound` where one is named
    for (const GenFigure& f : generalization_figures()) {
      if (!reported(plants, f.experiment, f.metric + "_bound")) continue;
      const double v = figure_of(p.runs, f.experiment, f.metric + "_bound");
      b[f.metric + "_bound"] = std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
    }
    j["bounds"] = std::move(b);
    nlohmann::ordered_json fails = nlohmann::ordered_json::array();
    if (p.commission_failure.empty()) {
      for (const std::string& e : generalization_experiments()) {
        const std::string why = task_failure(p.runs, e);
        if (!why.empty()) fails.push_back(e + ": " + why);
      }
    }
    j["task_failures"] = std::move(fails);
    array.push_back(std::move(j));
  }
  return array.dump();
}

}  // namespace

const std::vector<GenFigure>& generalization_figures() {
  // Goals: the generalization goals (median over unseen plants, worst unseen plant); the calibration
  // figures' goals are those of RESULTS.md's goals table (goals(), no worst goal set). Paper figures where
  // the paper gives one (the experiments' own `paper` values take precedence when they report one).
  static const std::vector<GenFigure> list = {
      {"grade", "grade_rms_deviation_m", true, 0.012, 0.02, 0.018},
      {"grade", "grade_max_deviation_m", true, 0.025, 0.04, kNone},
      {"trajectory", "line_horizontal_max_tip_error_m", true, 0.02, 0.03, 0.05},
      {"trajectory", "line_vertical_max_tip_error_m", true, 0.02, 0.03, 0.05},
      {"trajectory", "letters_max_tip_error_m", true, 0.03, 0.045, kNone},
      {"teleop", "rectangle_mean_tip_error_m", true, 0.012, 0.018, 0.0273},
      {"velocity", "ffpid_boom_mean_abs_error_steps_rad_s", true, 0.025, 0.04, 0.051},
      {"velocity", "ffpid_stick_mean_abs_error_steps_rad_s", true, 0.025, 0.04, 0.051},
      {"velocity", "ffpid_bucket_mean_abs_error_steps_rad_s", true, 0.025, 0.04, 0.051},
      {"velocity", "ffpid_boom_mean_abs_error_periodic_rad_s", true, 0.025, 0.04, 0.052},
      {"velocity", "ffpid_stick_mean_abs_error_periodic_rad_s", true, 0.025, 0.04, 0.052},
      {"velocity", "ffpid_bucket_mean_abs_error_periodic_rad_s", true, 0.025, 0.04, 0.052},
      {"bucket_lock", "bucket_lock_slow_mean_error_deg", true, 0.4, 0.6, 0.764},
      {"bucket_lock", "bucket_lock_fast_mean_error_deg", true, 1.0, 1.5, 3.274},
      {"dig", "dig_cycle_time_s", true, 11.0, 13.0, 12.0},
      {"dig", "dig_bucket_fill_fraction", false, 0.8, 0.75, kNone},
      {"joint_model", "pwm_error_p95", true, 0.008, 0.012, 0.01},
      {"calibration", "l1_error_m", true, 0.01, kNone, kNone},
      {"calibration", "l2_error_m", true, 0.01, kNone, kNone},
      {"calibration", "tip_error_mean_m", true, 0.015, kNone, kNone},
  };
  return list;
}

std::set<std::string> generalization_experiments() {
  std::set<std::string> out;
  for (const GenFigure& f : generalization_figures()) out.insert(f.experiment);
  return out;
}

std::vector<std::string> generalization_soils() {
  return {"loam", "stiff_clay", "sand_gravel"};
}

GenStat gen_stat(const std::vector<std::pair<std::uint64_t, double>>& values, bool at_most) {
  GenStat s;
  std::vector<double> v;
  for (const auto& [seed, x] : values) {
    if (!std::isfinite(x)) continue;
    v.push_back(x);
    if (std::isnan(s.worst) || (at_most ? x > s.worst : x < s.worst)) {
      s.worst = x;
      s.worst_seed = seed;
    }
  }
  s.n = static_cast<int>(v.size());
  s.median = quantile(v, 0.5);
  return s;
}

Result summarize_generalization(const std::vector<GenPlant>& plants, const std::string& seeds_note) {
  Result r;
  r.experiment = "generalization";
  r.title = "Generalization: the headline figures on family members nobody tuned for";
  r.summary =
      "Each member of the plant family (`family:SEED`, sim/src/plant_family.cpp: 5-40 t, both inclinometer "
      "models, three soils, new to worn valves) is commissioned from its installer's nominal file "
      "(`exc-bench commission`: both calibration procedures through the in-process daemon) and then runs the "
      "headline experiments (" +
      [] {
        std::string s;
        for (const std::string& e : generalization_experiments()) s += (s.empty() ? "`" : ", `") + e + "`";
        return s;
      }() +
      ") exactly as `exc-bench all --plants` runs them, judged by that plant's truth. Per figure: the median "
      "over the members that delivered it and the worst member (largest error, longest cycle, lowest "
      "fill) with its seed. A member that could not be commissioned, or a task that did not finish, is "
      "counted and named below; its figures are missing from the median and the worst, never replaced. " +
      seeds_note;

  const Failures fl = count_failures(plants);
  const int commission_failures = fl.commission, task_failures = fl.task;
  r.metric("gen_plants", static_cast<double>(plants.size()));
  r.metric("gen_commission_failures", commission_failures);
  r.metric("gen_task_failures", task_failures);
  r.metric("gen_timing_fit_refusals", fl.timing_refusals);

  r.tables.push_back(summary_table(r, plants, fl));
  r.tables.push_back(per_member_table(plants));
  if (!fl.table.rows.empty()) r.tables.push_back(fl.table);
  r.json_sections.emplace_back("plants", plants_json(plants));
  r.notes.push_back(
      "Bounds (`bound (median)`, `figure / bound (median)`; per member in the second table; JSON "
      "`gen_<metric>_bound_median`, `gen_<metric>_over_bound_median` and each member's `bounds`): the least "
      "a causal controller could reach on that member's identified model (its experiment's `<metric>_bound`, "
      "docs/CONTROL.md \"Bounds\"). The median of figure / bound is over each member's own ratio. \"none\": "
      "the "
      "figure has no honest bound (the bucket lock, the grade: the experiments' notes say why), or the "
      "member's valve timing was not identified (fit-timing refused: a template's dead time bounds nothing "
      "about the plant; the dig's strokes rest on the joint model and keep theirs); \"-\": none "
      "is computed (fill, the calibration figures). A ratio near 1 is a figure the plant's timing limits; "
      "a large one is the controller's or the calibration's to improve.");
  if (commission_failures + task_failures > 0) {
    r.notes.push_back(std::to_string(commission_failures) + " member(s) could not be commissioned and " +
                      std::to_string(task_failures) +
                      " task(s) did not finish: named in the last table (seed, what, reason).");
  }
  return r;
}

}  // namespace exc::bench
