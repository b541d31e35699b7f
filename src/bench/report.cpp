// Output of exc-bench: the printed tables, the JSON object of docs/OVERVIEW.md, trace files for the
// plotting script, and docs/RESULTS.md. JSON is written with nlohmann-json (escaping, numbers,
// non-finite values as null), never by hand.
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "bounds.hpp"
#include "exc/core/file_output.hpp"
#include "exc/core/run_program.hpp"

#ifndef EXC_SOURCE_DIR
#define EXC_SOURCE_DIR ""
#endif
#ifndef EXC_BENCH_PLOT_SCRIPT
#define EXC_BENCH_PLOT_SCRIPT ""
#endif

namespace exc::bench {

std::vector<double>& Trace::column(const std::string& key) {
  for (auto& [k, v] : columns)
    if (k == key) return v;
  columns.emplace_back(key, std::vector<double>{});
  return columns.back().second;
}

// ---- numbers ------------------------------------------------------------------------------

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string fmt_ms(double seconds, int digits) {
  return fmt(seconds * 1e3, digits);
}

std::string name_number(double v, int digits) {
  std::string s = fmt(std::abs(v), digits);
  std::replace(s.begin(), s.end(), '.', 'p');
  return s;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return v.empty() ? NAN : m;
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// ---- printing -----------------------------------------------------------------------------

namespace {

void print_table(const Table& t) {
  std::vector<std::size_t> w(t.header.size(), 0);
  for (std::size_t c = 0; c < t.header.size(); ++c) w[c] = t.header[c].size();
  for (const auto& row : t.rows)
    for (std::size_t c = 0; c < row.size() && c < w.size(); ++c) w[c] = std::max(w[c], row[c].size());
  auto line = [&](const std::vector<std::string>& cells) {
    std::string s;
    for (std::size_t c = 0; c < w.size(); ++c) {
      const std::string cell = c < cells.size() ? cells[c] : "";
      s += (c == 0 ? "" : "  ") + cell + std::string(w[c] - cell.size(), ' ');
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    std::cout << s << "\n";
  };
  line(t.header);
  std::string rule;
  for (std::size_t c = 0; c < w.size(); ++c) rule += (c == 0 ? "" : "  ") + std::string(w[c], '-');
  std::cout << rule << "\n";
  for (const auto& row : t.rows) line(row);
}

std::string markdown_table(const Table& t) {
  std::ostringstream s;
  auto row = [&](const std::vector<std::string>& cells) {
    s << "|";
    for (std::size_t c = 0; c < t.header.size(); ++c) s << " " << (c < cells.size() ? cells[c] : "") << " |";
    s << "\n";
  };
  row(t.header);
  s << "|";
  for (std::size_t c = 0; c < t.header.size(); ++c) s << " --- |";
  s << "\n";
  for (const auto& r : t.rows) row(r);
  return s.str();
}

/// A JSON number, or null for NaN and infinities (JSON has neither); nlohmann-json prints a
/// double as the shortest text that reads back as the same value.
nlohmann::ordered_json json_number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

/// Metric name -> value, in the order the experiment recorded them. A name recorded twice keeps
/// its first place and its last value (a JSON object holds a key once).
nlohmann::ordered_json json_object(const std::vector<std::pair<std::string, double>>& kv) {
  nlohmann::ordered_json o = nlohmann::ordered_json::object();
  for (const auto& [k, v] : kv) o[k] = json_number(v);
  return o;
}

/// v rounded to 6 significant digits: traces are for plots, and full precision would triple
/// the size of their files.
double six_digits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

/// The program's standard output, without trailing newlines ("" if it fails). No shell.
std::string run_capture(const std::vector<std::string>& argv) {
  std::string out;
  if (!exc::core::run_program_capture(argv, out).ok()) return "";
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

void print_result(const Result& r) {
  std::cout << "\n== " << r.experiment << ": " << r.title << "\n";
  std::cout << "plant " << r.plant << ", machine " << r.machine << ", seed " << r.seed << "\n\n";
  for (const Table& t : r.tables) {
    print_table(t);
    std::cout << "\n";
  }
  for (const std::string& n : r.notes) std::cout << n << "\n\n";
  std::cout << "(" << fmt(r.wall_time_s, 1) << " s wall)\n";
}

std::string result_json(const Result& r) {
  nlohmann::ordered_json j;
  j["experiment"] = r.experiment;
  j["plant"] = r.plant;
  j["machine"] = r.machine;
  j["seed"] = r.seed;
  j["metrics"] = json_object(r.metrics);
  j["paper"] = json_object(r.paper);
  for (const auto& [key, text] : r.json_sections) j[key] = nlohmann::ordered_json::parse(text);
  return j.dump(2) + "\n";
}

std::string portable_paths(std::string text) {
  // Files under --out are committed (docs/): they name the checkout's files relative to it and the
  // commission cache as $TMPDIR, never a path of the machine that ran the bench.
  auto replace_all = [&](std::string from, const std::string& to) {
    if (from.empty() || from == "/") return;
    if (from.back() != '/') from += '/';
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  };
  std::error_code ec;
  const std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
  if (!ec) replace_all(tmp.string(), "$TMPDIR/");
  const std::filesystem::path cwd = std::filesystem::current_path(ec);
  if (!ec) replace_all(cwd.string(), "");
  return text;
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  // The one atomic save (exc/core/file_output.hpp): a reader never sees half a file, a fixed
  // PATH.tmp link is never followed, a device or FIFO as PATH is refused.
  exc::core::atomic_save(p, text);
}

void write_traces(const Result& r, const std::string& dir) {
  for (const Trace& t : r.traces) {
    nlohmann::ordered_json j;
    j["experiment"] = r.experiment;
    j["attributes"] = nlohmann::ordered_json::object();
    for (const auto& [k, v] : t.attributes) j["attributes"][k] = v;
    j["columns"] = nlohmann::ordered_json::object();
    for (const auto& [name, values] : t.columns) {
      nlohmann::ordered_json column = nlohmann::ordered_json::array();
      for (const double v : values)
        column.push_back(std::isfinite(v) ? json_number(six_digits(v)) : json_number(v));
      j["columns"][name] = std::move(column);
    }
    write_text_file(dir + "/" + t.name + ".trace.json", portable_paths(j.dump() + "\n"));
  }
}

bool run_plot_script(const std::string& results_dir, const std::vector<std::string>& names) {
  std::string script;
  for (const std::string& cand :
       {std::string(EXC_SOURCE_DIR) + "/src/bench/plot_results.py", std::string(EXC_BENCH_PLOT_SCRIPT)}) {
    std::error_code ec;
    if (!cand.empty() && std::filesystem::is_regular_file(cand, ec)) {
      script = cand;
      break;
    }
  }
  if (script.empty()) {
    std::cerr << "exc-bench: plot_results.py not found: no plots\n";
    return false;
  }
  // Debian's python3 has matplotlib (python3-matplotlib); a python3 earlier on PATH may not.
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> argv{python, script, results_dir};  // an argument vector, no shell
  argv.insert(argv.end(), names.begin(), names.end());
  const exc::core::ProgramResult rc = exc::core::run_program(argv);
  if (!rc.ok()) {
    std::cerr << "exc-bench: plotting failed (" << exc::core::describe_command(argv) << ", status "
              << rc.exit_code << (rc.error.empty() ? "" : ", " + rc.error) << ")\n";
    return false;
  }
  return true;
}

const std::vector<Goal>& goals() {
  // The goals of the calibration, control and earthmoving figures (docs/CALIBRATION.md, docs/CONTROL.md,
  // docs/TASKS.md).
  static const std::vector<Goal> list = {
      {"calibration", "l1_error_m", 0.01, true, "calibration"},
      {"calibration", "l2_error_m", 0.01, true, "calibration"},
      {"calibration", "alpha1_error_deg", 0.2, true, "calibration"},
      {"calibration", "alpha2_error_deg", 0.2, true, "calibration"},
      {"calibration", "alpha3_error_deg", 0.5, true, "calibration"},
      {"calibration", "tip_error_mean_m", 0.015, true, "calibration"},
      {"calibration", "poses_used", 12, true, "calibration"},
      {"joint_model", "pwm_error_p95", 0.01, true, "calibration"},
      {"joint_model", "sweep_seconds_per_joint", 180, true, "calibration"},
      {"estimator", "boom_omega_rms_error_rad_s", 0.03, true, "control"},
      {"estimator", "stick_omega_rms_error_rad_s", 0.03, true, "control"},
      {"estimator", "bucket_omega_rms_error_rad_s", 0.05, true, "control"},
      {"estimator", "boom_omega_lag_s", 0.025, true, "control"},
      {"estimator", "stick_omega_lag_s", 0.025, true, "control"},
      {"estimator", "bucket_omega_lag_s", 0.025, true, "control"},
      {"velocity", "ffpid_boom_mean_abs_error_steps_rad_s", 0.025, true, "control"},
      {"velocity", "ffpid_stick_mean_abs_error_steps_rad_s", 0.025, true, "control"},
      {"velocity", "ffpid_bucket_mean_abs_error_steps_rad_s", 0.025, true, "control"},
      {"velocity", "ffpid_boom_mean_abs_error_periodic_rad_s", 0.03, true, "control"},
      {"velocity", "ffpid_stick_mean_abs_error_periodic_rad_s", 0.03, true, "control"},
      {"velocity", "ffpid_bucket_mean_abs_error_periodic_rad_s", 0.03, true, "control"},
      {"velocity", "ordering_ffpid_pid_ff_count", 6, false, "control"},
      {"velocity", "ffpid_stick_settling_time_s", 0.4, true, "control"},
      {"trajectory", "line_horizontal_max_tip_error_m", 0.02, true, "control"},
      {"trajectory", "line_vertical_max_tip_error_m", 0.02, true, "control"},
      {"trajectory", "letters_max_tip_error_m", 0.03, true, "control"},
      {"teleop", "rectangle_mean_tip_error_m", 0.015, true, "control"},
      {"bucket_lock", "bucket_lock_slow_mean_error_deg", 0.5, true, "control"},
      {"bucket_lock", "bucket_lock_fast_mean_error_deg", 1.5, true, "control"},
      {"", "loop_compute_p99_s", 20e-6, true, "control"},
      {"dig", "dig_cycle_time_s", 12, true, "dig and grade"},
      {"dig", "dig_bucket_fill_fraction", 0.8, false, "dig and grade"},
      {"grade", "grade_rms_deviation_m", 0.015, true, "dig and grade"},
      {"grade", "grade_max_deviation_m", 0.03, true, "dig and grade"},
  };
  return list;
}

std::set<std::string> goal_experiments() {
  std::set<std::string> out;
  for (const Goal& g : goals()) {
    if (!g.experiment.empty()) out.insert(g.experiment);
  }
  return out;
}

std::string sanitize_plant(const std::string& plant) {
  std::string s = std::filesystem::path(plant).stem().string();
  if (plant.rfind("family:", 0) == 0) s = "family_" + plant.substr(7);
  for (char& ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') ch = '_';
  }
  return s;
}

namespace {

/// The goal's metric in these results (the worst over every experiment for a goal without one;
/// NaN when none measured it) and the paper's figure (NaN when none).
std::pair<double, double> goal_value(const Goal& g, const std::vector<Result>& results) {
  double value = std::numeric_limits<double>::quiet_NaN();
  double paper = std::numeric_limits<double>::quiet_NaN();
  for (const Result& r : results) {
    if (!g.experiment.empty() && r.experiment != g.experiment) continue;
    for (const auto& [name, v] : r.metrics) {
      if (name != g.metric || !std::isfinite(v)) continue;
      if (std::isnan(value) || (g.at_most ? v > value : v < value)) value = v;
    }
    for (const auto& [name, v] : r.paper) {
      if (name == g.metric) paper = v;
    }
  }
  return {value, paper};
}

/// Enough decimals to show a figure of this size.
int digits_for(double v) {
  const double a = std::abs(v);
  if (a == 0.0) return 0;
  if (a < 1e-3) return 6;
  if (a < 0.1) return 4;
  if (a < 10) return 3;
  return 1;
}

std::string goal_cell(const Goal& g, double v) {
  if (std::isnan(v)) return "not measured";
  const bool met = g.at_most ? v <= g.bound : v >= g.bound;
  return fmt(v, digits_for(v)) + (met ? " (met)" : " (**missed**)");
}

/// "; bound B (figure / bound)" when the goal's experiment reports `<metric>_bound` (bounds.hpp),
/// "; bound none" when it reports it as null, "" when it names none.
std::string bound_note(const Goal& g, double v, const std::vector<Result>& results) {
  if (g.experiment.empty() || std::isnan(v)) return "";
  for (const Result& r : results) {
    if (r.experiment != g.experiment) continue;
    for (const auto& [name, b] : r.metrics) {
      if (name != g.metric + "_bound") continue;
      if (!std::isfinite(b)) return "; bound none";
      return "; bound " + fmt_bound(b) + " (" + fmt_ratio(v, b) + "x)";
    }
  }
  return "";
}

std::string goals_markdown(const std::vector<PlantResults>& plants) {
  std::ostringstream md;
  md << "## Goals across plants\n\n"
        "The goals (goals to reach and report, not test thresholds), measured on the main plant "
        "and again on each further plant of `exc-bench all --plants`. Every plant is *commissioned* first "
        "(`exc-bench commission`: both calibration procedures through the in-process daemon, then solve and "
        "fit), so each column is the figure a user gets from the machine file the calibration tools "
        "produced, judged against that plant's truth; `family:N` plants are generated members of the plant "
        "family that nobody tuned for. `loop_compute_p99_s` is the worst over the experiments that report "
        "it. A missed goal is reported as missed; the sections below say why. \"bound B (Rx)\": the least a "
        "causal controller could reach on that plant's identified model and the figure over it (the "
        "experiment's `<metric>_bound`; docs/CONTROL.md \"Bounds\"); \"bound none\": the figure has no "
        "honest "
        "bound there.\n\n";
  Table t;
  t.header = {"metric", "goal set", "goal", "paper"};
  for (const PlantResults& p : plants) t.header.push_back(p.plant);
  int met = 0;
  int measured = 0;
  for (const Goal& g : goals()) {
    std::vector<std::string> row{
        "`" + g.metric + "`" + (g.experiment.empty() ? "" : " (" + g.experiment + ")"), g.issue,
        std::string(g.at_most ? "<= " : ">= ") + fmt(g.bound, digits_for(g.bound))};
    double paper = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::string> cells;
    for (const PlantResults& p : plants) {
      const auto [v, pv] = goal_value(g, p.results);
      if (!std::isnan(pv)) paper = pv;
      if (!std::isnan(v)) {
        ++measured;
        if (g.at_most ? v <= g.bound : v >= g.bound) ++met;
      }
      cells.push_back(goal_cell(g, v) + bound_note(g, v, p.results));
    }
    row.push_back(std::isnan(paper) ? "" : fmt(paper, digits_for(paper)));
    row.insert(row.end(), cells.begin(), cells.end());
    t.rows.push_back(std::move(row));
  }
  md << markdown_table(t) << "\n";
  md << met << " of " << measured << " measured figures meet their goal.\n\n";
  for (const PlantResults& p : plants) {
    md << "- `" << p.plant << "`: machine file `" << p.machine << "`";
    if (&p != &plants.front()) md << "; JSON in `results/plants/" << sanitize_plant(p.plant) << "/`";
    md << "\n";
    for (const std::string& f : p.failed) md << "  - failed: " << f << "\n";
  }
  md << "\n";
  return md.str();
}

}  // namespace

std::string results_markdown(const std::vector<Result>& results, const Options& o, double total_wall_s,
                             const std::vector<PlantResults>& plants) {
  std::ostringstream md;
  std::string commit;
  if (std::string(EXC_SOURCE_DIR).empty() == false) {
    commit = run_capture({"git", "-C", EXC_SOURCE_DIR, "rev-parse", "HEAD"});
  }
  if (commit.empty()) commit = "unknown";
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  utsname u{};
  uname(&u);
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);

  md << "# excavatord — results in simulation\n\n";
  md << "The figures of this product, measured by `exc-bench` on the simulated excavator (the MuJoCo "
        "hydraulic plant of `sim/`, driven through its CAN frames by the same `ControlLoop` that "
        "`excavatord` runs, in lock-step). Nothing below is typed in by hand: every number is measured "
        "by the experiment that prints it, and the JSON of each experiment is in `docs/results/`.\n\n";
  md << "Generated " << date << " from commit `" << commit << "` (the working tree may have held "
     << "uncommitted changes on top of it), on " << u.sysname << " " << u.release << " " << u.machine
     << " with " << cpus << " CPUs; plant `" << std::filesystem::path(o.plant_file).filename().string()
     << "`, machine file `" << std::filesystem::path(o.machine_file).filename().string() << "`, seed "
     << o.seed << "; all experiments took " << fmt(total_wall_s, 1) << " s of wall time.\n\n";
  md << "## How to reproduce\n\n```sh\n"
        "cmake -S . -B build -G Ninja\n"
        "cmake --build build --target exc-bench\n"
        "build/src/bench/exc-bench all --out docs        # this file, docs/results/*.json and *.png\n"
        "build/src/bench/exc-bench list                  # the experiments\n"
        "build/src/bench/exc-bench stroke_times --plant sim/plants/xe75d.yaml --json $TMPDIR/x.json\n"
        "```\n\n"
        "Plots need `/usr/bin/python3` with matplotlib (Debian `python3-matplotlib`); the script is "
        "`src/bench/plot_results.py` and reads the `*.trace.json` files next to the plots.\n\n";
  md << "**Machine files and calibration.** `exc-bench all` (this file) always commissions its plants, so "
        "every figure here comes from the machine file the calibration tools produced on that plant. "
        "Run alone, without `--plant`, an experiment uses the shipped "
        "*nominal* machine file (`config/machines/<plant>.yaml`: manufacturer lengths, zero sensor offsets, "
        "a "
        "generic joint model), so the figures that depend on calibration show what the nominal file gives. "
        "With `--plant P` and a nominal machine file, exc-bench first *commissions* the plant as a user "
        "would "
        "(`exc-bench commission`: `exc-calibrate-arm collect` + `solve` and `exc-fit-joints collect` + `fit` "
        "through the in-process daemon, cached under `$TMPDIR/excavatord-commission/`, keyed by the plant "
        "file, the nominal file, the seed and the exc-bench executable's sha256, so a file commissioned by "
        "another build is not reused) and "
        "benchmarks with the calibrated file; each experiment's header names the machine file it used. "
        "`calibration` and `joint_model` commission themselves and judge the result against the plant's "
        "truth.\n\n";
  md << "Metric names in the JSON are snake_case with the SI unit as suffix and are stable once "
        "published; `paper` holds the paper's (or a published) figure where one exists. `<metric>_bound` "
        "beside a headline figure is the least a causal controller could reach on the identified plant "
        "(from the machine file's valve timing and joint model and the experiment's reference; null "
        "where no honest bound exists, each experiment's note says why; docs/CONTROL.md \"Bounds\"), "
        "and the tables show the figure over it.\n\n";
  md << "**The figure baseline.** `results/baseline.json` holds the best measured value of every "
        "headline figure (the goals table's on each plant, and the generalization's medians, worsts and "
        "failure counts); the CTest test `exc_bench_figure_baseline` fails when a figure here is worse "
        "than its baseline (by more than 3 %, another build's rounding) unless `results/trades.json` "
        "records the trade (figure, from, to, and what was traded for what), and when a figure got "
        "better without being locked in. After `exc-bench all`, lock the figures in with `python3 "
        "test/bench/check_figure_baseline.py docs --update`."
        "\n\n";

  if (!plants.empty()) md << goals_markdown(plants);

  int n = 0;
  for (const Result& r : results) {
    md << "## " << ++n << ". " << r.title << " (`" << r.experiment << "`)\n\n";
    if (!r.summary.empty()) md << r.summary << "\n\n";
    for (const Table& t : r.tables) md << markdown_table(t) << "\n";
    for (const auto& [png, caption] : r.plots) {
      std::error_code ec;
      const std::string path = o.out_dir + "/results/" + png;
      if (std::filesystem::exists(path, ec)) {
        md << "![" << caption << "](results/" << png << ")\n\n*" << caption << "*\n\n";
      } else {
        md << "*(plot `" << png << "` not generated: see the plotting note above)*\n\n";
      }
    }
    for (const std::string& note : r.notes) md << note << "\n\n";
    md << "Data: [`results/" << r.experiment << ".json`](results/" << r.experiment << ".json); "
       << fmt(r.wall_time_s, 1) << " s wall.\n\n";
  }
  return md.str();
}

}  // namespace exc::bench
