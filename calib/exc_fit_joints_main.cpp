// exc-fit-joints: the equivalent joint models of Eq. (9) from constant-duty runs (Section III-B).
//
//   exc-fit-joints --machine M.yaml --data SWEEPS.csv [--report R.json] [--p-ref 0.6] [--no-plots]
//   exc-fit-joints --machine M.yaml --from-log EXC_STATE.lcmlog [--drop-interrupted] ...
//     (an lcm-logger file of the daemon's calibration sweep tasks: calib/README.md)
//   exc-fit-joints collect --machine M.yaml --key KEY --out SWEEPS.csv [--levels ...] [--run-s 2.5]
//   exc-fit-joints derive --machine M.yaml --out G.yaml   (every gain from M's model, nothing fitted)
//
// The fit re-derives every gain from the fitted model (exc/calib/gain_design.hpp; --keep-gains
// leaves them), keeping the keys provenance.gains.overrides names.
//   exc-fit-joints collect-timing --machine M.yaml --key KEY --out TIMING.csv [--resume] [--joints ...]
//   exc-fit-joints fit-timing --machine M.yaml --data TIMING.csv [--report R.json] [--dry-run]
//     (the valves' timing per joint and direction: dead time, spool lag, hysteresis, dead-zone
//     edge; written to velocity_estimate.valves with provenance.valves; docs/CALIBRATION.md)
//
// Exit codes: 0 done (a joint that misses the pwm_error goal is written and flagged on stderr and
// in provenance.joint_model.note); 1 bad input (data, machine file: nothing written); 2 a usage
// error or an output that is one of the inputs (nothing written); 3 writing failed (every output
// is checked before any is replaced: the previous machine file is intact unless the message says
// it was written); 4 collect stopped before the end of its schedule (fault,
// Ctrl-C: the runs so far are kept in SWEEPS.csv.partial, the machine sent neutral and disabled).
#include <CLI/CLI.hpp>

#include <array>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>

#include "exc/calib/collect.hpp"
#include "exc/calib/gain_design.hpp"
#include "exc/calib/joint_fit.hpp"
#include "exc/calib/lcm_link.hpp"
#include "exc/calib/output_files.hpp"
#include "exc/calib/report.hpp"
#include "exc/calib/valve_timing.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc_cli.hpp"

namespace {

// What the two collect commands (sweeps, valve timing) share: the outputs-over-inputs rule, the
// joints named on the command line, the --resume read of the partial file, and the save of what
// was collected (complete: --out; stopped: the partial file the next --resume continues).

// False (the reason printed) when an output would overwrite an input.
bool collect_outputs_allowed(const std::string& machine_file, const std::string& key_file,
                             const std::string& out, const std::string& partial) {
  try {
    exc::calib::refuse_outputs_over_inputs(
        {{"the machine file (--machine)", machine_file}, {"the key (--key)", key_file}},
        {{"--out", out}, {"the partial file", partial}});
    return true;
  } catch (const exc::calib::OutputError& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; nothing written\n";
    return false;
  }
}

std::array<bool, 3> joint_mask(const std::vector<std::string>& joints) {
  static constexpr const char* kNames[3] = {"boom", "stick", "bucket"};
  std::array<bool, 3> mask{false, false, false};
  for (const std::string& j : joints)
    for (std::size_t k = 0; k < 3; ++k)
      if (j == kNames[k]) mask[k] = true;
  return mask;
}

// --resume: the partial file's data and the run numbers it holds; false (said why) when there is none.
template <class Data, class Load, class Runs, class DoneRuns>
bool resume_partial(const std::string& partial, Load load, Runs runs, std::optional<Data>& resumed,
                    DoneRuns& done_runs) {
  if (!std::filesystem::exists(partial)) {
    std::cerr << "exc-fit-joints: --resume: " << partial << " does not exist (nothing to continue)\n";
    return false;
  }
  resumed = load(partial);
  done_runs = runs(*resumed);
  std::cout << "resume: " << resumed->samples.size() << " samples, " << done_runs.size() << " runs from "
            << partial << "\n";
  return true;
}

// Writes the collected CSV atomically; false (said why) when it could not.
bool save_collected(bool complete, bool resumed, const std::string& out, const std::string& partial,
                    const std::string& csv) {
  try {
    exc::calib::PreparedFile f(complete ? out : partial, csv);
    f.commit();
    if (complete && resumed) std::filesystem::remove(partial);
    return true;
  } catch (const std::system_error& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "\n";
    return false;
  }
}

struct CollectArgs {
  std::string machine_file, out, key_file, client_id = "exc-fit-joints", lcm_url = exc::lcm::kDefaultUrl;
  std::vector<std::string> joints{"boom", "stick", "bucket"};
  bool resume = false;
  exc::calib::SweepCollectOptions o;
};

// The sweep schedule through the running daemon (calib/README.md "exc-fit-joints", "collect").
int collect(CollectArgs a) {
  using namespace exc;
  const std::string partial = a.out + ".partial";
  if (!collect_outputs_allowed(a.machine_file, a.key_file, a.out, partial)) return 2;
  const core::MachineConfig machine = core::load_machine_config(a.machine_file);
  a.o.joints = joint_mask(a.joints);
  std::optional<calib::SweepData> resumed;
  if (a.resume && !resume_partial(
                      partial, [](const std::string& f) { return calib::load_sweep_data(f); },
                      [](const calib::SweepData& d) { return calib::runs_in(d); }, resumed, a.o.done_runs))
    return 1;
  calib::LcmSession session = calib::open_lcm_link(a.key_file, a.lcm_url, a.client_id);
  calib::LcmMachineLink& link = *session.link;
  std::cout << "collect: sweeps through " << link.describe() << "\n" << std::flush;
  const calib::SweepCollectResult r =
      calib::collect_sweeps(link, machine, a.o, &calib::stop_requested(), [](const std::string& line) {
        std::cout << line << "\n" << std::flush;
      });
  const calib::SweepData data = resumed ? calib::append_sweeps(*resumed, r.data) : r.data;
  if (!save_collected(r.complete, resumed.has_value(), a.out, partial, calib::to_csv(data))) return 3;
  // The seconds of motion as the fit counts them (what provenance.joint_model records), from the
  // data just written; the seconds with a duty applied are more (runs in the dead zone, stops).
  std::array<double, 3> duty_s{};
  for (std::size_t i = 1; i < data.samples.size(); ++i)
    for (std::size_t j = 0; j < 3; ++j)
      if (data.samples[i].duty[j] != 0.0) duty_s[j] += data.samples[i].t_s - data.samples[i - 1].t_s;
  std::cout << std::fixed << std::setprecision(1);
  try {
    const calib::JointFitResult fit = calib::fit_joints(data, machine);
    std::cout << "seconds of motion (as the fit counts them): boom " << fit.joints[0].seconds_of_motion
              << " s, stick " << fit.joints[1].seconds_of_motion << " s, bucket "
              << fit.joints[2].seconds_of_motion << " s\n";
  } catch (const std::exception& e) {
    std::cout << "seconds of motion: the fit does not take this data yet (" << e.what() << ")\n";
  }
  std::cout << "seconds with a duty applied: boom " << duty_s[0] << " s, stick " << duty_s[1] << " s, bucket "
            << duty_s[2] << " s (" << r.runs << " runs, " << r.seconds << " s in all"
            << (r.pauses > 0 ? ", " + std::to_string(r.pauses) + " pauses for a fault" : std::string())
            << ")\n";
  for (const std::string& n : r.notes) std::cout << "note: " << n << "\n";
  if (!r.complete) {
    std::cerr << "exc-fit-joints: collect stopped: " << r.reason << "; machine sent neutral and disabled; "
              << data.samples.size() << " samples kept in " << partial
              << "; continue with the same command and --resume\n";
    return 4;
  }
  std::cout << "wrote " << a.out << ": " << data.samples.size() << " samples; next: exc-fit-joints --machine "
            << a.machine_file << " --data " << a.out << "\n";
  return 0;
}

// exc-fit-joints derive: the gains from the machine file's model alone (after a hand edit of the
// valve timing, or to see what the rule gives): M is read, G written (G may be M: then M.bak).
int derive(const std::string& machine_file, const std::string& out_file, bool dry_run) {
  using namespace exc;
  try {
    calib::refuse_outputs_over_inputs({}, {{"--out", out_file}, {"the output's backup", out_file + ".bak"}});
    const core::MachineConfig machine = core::load_machine_config(machine_file);
    const calib::PlantModel plant = calib::valve_model_from(machine);
    const calib::DerivedGains d = calib::derive_gains(plant, machine);
    std::cout << calib::format_derivation(plant, d);
    core::MachineConfig out = calib::apply_derived_gains(machine, d);
    if (!out.provenance.gains.overrides.empty())
      std::cout << "kept as set by hand: " << out.provenance.gains.overrides << "\n";
    if (dry_run) {
      std::cout << "dry run: nothing written\n";
      return 0;
    }
    out.provenance.date = calib::utc_date_today();
    out.provenance.source = "exc-fit-joints derive";
    calib::check_writable(out_file);
    // A new file starts as a copy of the machine file, so that the save keeps its header and
    // comments (what machine this is) as it does when G is M.
    std::error_code ec;
    if (!std::filesystem::exists(out_file, ec)) std::filesystem::copy_file(machine_file, out_file);
    core::save_machine_config(out, out_file);
    std::cout << "wrote " << out_file << "\n";
    return 0;
  } catch (const calib::OutputError& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; nothing written\n";
    return 2;
  } catch (const core::ConfigError& e) {
    std::cerr << e.what() << "\nexc-fit-joints: nothing written\n";
  } catch (const std::system_error& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; " << out_file << " is unchanged\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; nothing written\n";
  }
  return 1;
}

struct TimingArgs {
  std::string machine_file, out, key_file, client_id = "exc-fit-joints", lcm_url = exc::lcm::kDefaultUrl;
  std::vector<std::string> joints{"boom", "stick", "bucket"};
  bool resume = false;
  exc::calib::TimingCollectOptions o;
};

// The valve-timing excitations through the running daemon (docs/CALIBRATION.md).
int collect_timing(TimingArgs a) {
  using namespace exc;
  const std::string partial = a.out + ".partial";
  if (!collect_outputs_allowed(a.machine_file, a.key_file, a.out, partial)) return 2;
  const core::MachineConfig machine = core::load_machine_config(a.machine_file);
  a.o.joints = joint_mask(a.joints);
  std::optional<calib::TimingData> resumed;
  if (a.resume &&
      !resume_partial(
          partial, [](const std::string& f) { return calib::load_timing_data(f); },
          [](const calib::TimingData& d) { return calib::timing_runs_in(d); }, resumed, a.o.done_runs))
    return 1;
  calib::LcmSession session = calib::open_lcm_link(a.key_file, a.lcm_url, a.client_id);
  calib::LcmMachineLink& link = *session.link;
  std::cout << "collect-timing: through " << link.describe() << "\n" << std::flush;
  const calib::TimingCollectResult r =
      calib::collect_timing(link, machine, a.o, &calib::stop_requested(), [](const std::string& line) {
        std::cout << line << "\n" << std::flush;
      });
  const calib::TimingData data = resumed ? calib::append_timing(*resumed, r.data) : r.data;
  if (!save_collected(r.complete, resumed.has_value(), a.out, partial, calib::to_csv(data))) return 3;
  std::cout << std::fixed << std::setprecision(1) << "seconds with a duty applied: boom " << r.motion_s[0]
            << " s, stick " << r.motion_s[1] << " s, bucket " << r.motion_s[2] << " s (" << r.runs
            << " runs, " << r.seconds << " s in all)\n";
  for (const std::string& n : r.notes) std::cout << "note: " << n << "\n";
  if (!r.complete) {
    std::cerr << "exc-fit-joints: collect-timing stopped: " << r.reason
              << "; machine sent neutral and disabled; " << data.samples.size() << " samples kept in "
              << partial << "; continue with the same command and --resume\n";
    return 4;
  }
  std::cout << "wrote " << a.out << ": " << data.samples.size()
            << " samples; next: exc-fit-joints fit-timing --machine " << a.machine_file << " --data " << a.out
            << "\n";
  return 0;
}

struct FitTimingArgs {
  std::string machine_file, data_file, report;
  bool dry_run = false;
  bool keep_gains = false;
};

int fit_timing(FitTimingArgs a) {
  using namespace exc;
  if (a.report.empty())
    a.report = std::filesystem::path(a.machine_file).replace_extension(".fit-timing.json").string();
  try {
    calib::refuse_outputs_over_inputs(
        {{"the data file (--data)", a.data_file}, {"the machine file", a.machine_file}},
        {{"--report", a.report}, {"the machine file's backup", a.machine_file + ".bak"}});
    calib::refuse_outputs_over_inputs({{"the data file (--data)", a.data_file}},
                                      {{"--machine", a.machine_file}});
  } catch (const calib::OutputError& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; nothing written\n";
    return 2;
  }
  const core::MachineConfig machine = core::load_machine_config(a.machine_file);
  const calib::TimingData data = calib::load_timing_data(a.data_file);
  const calib::ValveTimingFit fit = calib::fit_valve_timing(data, machine);
  std::cout << calib::format_timing_report(fit);
  if (a.dry_run) {
    std::cout << "dry run: nothing written\n";
    return 0;
  }
  // Every gain again from the timing just identified (keys provenance.gains.overrides names kept),
  // as the joint fit does; --keep-gains leaves them.
  core::MachineConfig out = calib::apply_valve_timing(machine, fit, data.sha256_hex, calib::utc_date_today());
  if (!a.keep_gains) out = calib::rederive_gains(out);
  try {
    calib::PreparedFile report_file(a.report,
                                    calib::to_json(fit, data.label, data.sha256_hex).dump(2) + "\n");
    calib::check_writable(a.machine_file);
    core::save_machine_config(out, a.machine_file);
    try {
      report_file.commit();
    } catch (const std::system_error& e) {
      std::cerr << "exc-fit-joints: " << a.machine_file
                << " was written, but the report was not: " << e.what() << "\n";
      return 3;
    }
  } catch (const std::system_error& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "; " << a.machine_file << " is unchanged\n";
    return 3;
  }
  std::cout << "wrote " << a.machine_file << " (previous version kept as " << a.machine_file << ".bak) and "
            << a.report << "\n";
  return 0;
}

// The fit's own command line (no subcommand): exc-fit-joints --machine M (--data CSV | --from-log LOG).
struct FitArgs {
  std::string machine_file, data_file, log_file, report;
  bool no_plots = false, dry_run = false, keep_gains = false;
  exc::calib::StateRowOptions log_options;
  exc::calib::JointFitOptions o;
};

// Each command's options, one function each, so that main reads as: the commands, then which ran.
void add_fit_options(CLI::App& app, FitArgs& f) {
  app.add_option("--machine", f.machine_file,
                 "machine file to update (atomically; FILE.bak keeps the old one)");
  CLI::Option* data_opt = app.add_option("--data", f.data_file, "sweep CSV (calib/README.md)");
  CLI::Option* log_opt = app.add_option("--from-log", f.log_file,
                                        "lcm-logger file with the EXC_STATE of the daemon's sweep tasks");
  data_opt->excludes(log_opt);
  log_opt->excludes(data_opt);
  app.add_flag("--drop-interrupted", f.log_options.drop_interrupted,
               "--from-log: leave out sweeps a fault or a stop ended (default: refuse the log)");
  app.add_option("--report", f.report, "JSON statistics (default: MACHINE.fit-joints.json)");
  app.add_option("--p-ref", f.o.p_ref, "reference duty of stage 1")->check(CLI::Range(0.05, 1.0));
  app.add_option("--transient-s", f.o.transient_s, "dropped after each change of duty [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--pwm-error-goal", f.o.pwm_error_goal,
                 "a joint whose held-out pwm_error_p95 exceeds this is flagged (goal missed)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-plots", f.no_plots, "do not draw the PNGs");
  app.add_flag("--dry-run", f.dry_run, "fit and report, write nothing");
  app.add_flag("--keep-gains", f.keep_gains,
               "write the fitted model only: leave every gain as the file has it");
}

struct DeriveArgs {
  std::string machine_file, out;
  bool dry_run = false;
};

CLI::App* add_derive_command(CLI::App& app, DeriveArgs& d) {
  CLI::App* dv = app.add_subcommand(
      "derive", "every gain from the machine file's model (valve timing, joint model), nothing fitted");
  dv->add_option("--machine", d.machine_file, "machine file with the identified model")->required();
  dv->add_option("--out", d.out, "machine file to write (may be --machine: the old one kept as .bak)")
      ->required();
  dv->add_flag("--dry-run", d.dry_run, "derive and print, write nothing");
  return dv;
}

CLI::App* add_collect_command(CLI::App& app, CollectArgs& ca) {
  CLI::App* c =
      app.add_subcommand("collect", "run the sweeps through the running daemon (LCM) into a data file");
  c->add_option("--machine", ca.machine_file, "machine file (soft limits, joint model for the margins)")
      ->required();
  c->add_option("--out", ca.out, "sweep CSV to write (SWEEPS.csv.partial if interrupted)")->required();
  c->add_option("--key", ca.key_file, "this station's key file (as exc-teleop --key)")->required();
  c->add_option("--client-id", ca.client_id, "client id the key belongs to");
  c->add_option("--lcm", ca.lcm_url, "LCM URL of the daemon")->check(exc::lcm::lcm_url_validator());
  c->add_option("--p-ref", ca.o.p_ref, "reference duty of stage 1")->check(CLI::Range(0.05, 1.0));
  c->add_option("--levels", ca.o.levels, "stage-2 duties, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(0.01, 1.0));
  c->add_option("--run-s", ca.o.run_s, "stage-2 run length [s]")->check(CLI::Range(0.5, 60.0));
  c->add_flag("--resume", ca.resume, "continue from OUT.partial: the runs it holds are not run again");
  c->add_option("--ground-z-m", ca.o.ground_z_m,
                "the ground's height in the boom foot pin's frame [m]: the sweeps keep the bucket above it");
  c->add_option("--joints", ca.joints, "joints to sweep, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"boom", "stick", "bucket"}));
  return c;
}

CLI::App* add_collect_timing_command(CLI::App& app, TimingArgs& ta) {
  CLI::App* ct = app.add_subcommand(
      "collect-timing",
      "run the valve-timing excitations (duty steps from rest, staircases through each dead zone at two "
      "postures) through the running daemon into a data file; after the joint fit (its dead zones place "
      "the staircases)");
  ct->add_option("--machine", ta.machine_file, "machine file (soft limits, joint model)")->required();
  ct->add_option("--out", ta.out, "timing CSV to write (TIMING.csv.partial if interrupted)")->required();
  ct->add_option("--key", ta.key_file, "this station's key file (as exc-teleop --key)")->required();
  ct->add_option("--client-id", ta.client_id, "client id the key belongs to");
  ct->add_option("--lcm", ta.lcm_url, "LCM URL of the daemon")->check(exc::lcm::lcm_url_validator());
  ct->add_flag("--resume", ta.resume, "continue from OUT.partial: the runs it holds are not run again");
  ct->add_option("--ground-z-m", ta.o.ground_z_m,
                 "the ground's height in the boom foot pin's frame [m]: the runs keep the bucket above it");
  ct->add_option("--joints", ta.joints, "joints to excite, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"boom", "stick", "bucket"}));
  return ct;
}

CLI::App* add_fit_timing_command(CLI::App& app, FitTimingArgs& fa) {
  CLI::App* ft = app.add_subcommand(
      "fit-timing",
      "fit dead time, spool lag, hysteresis and dead-zone edge per joint and direction from collect-timing "
      "data; writes velocity_estimate.valves and provenance.valves");
  ft->add_option("--machine", fa.machine_file,
                 "machine file to update (atomically; FILE.bak keeps the old one)")
      ->required();
  ft->add_option("--data", fa.data_file, "timing CSV of collect-timing")->required();
  ft->add_option("--report", fa.report, "JSON statistics (default: MACHINE.fit-timing.json)");
  ft->add_flag("--dry-run", fa.dry_run, "fit and report, write nothing");
  ft->add_flag("--keep-gains", fa.keep_gains, "leave the gains as the file has them (no re-derivation)");
  return ft;
}

// The fit itself: the data (CSV or lcm log), fit_joints, the gains re-derived unless --keep-gains,
// then the outputs (write_fit). Exit codes as calib/README.md.
int fit(FitArgs a) {
  using namespace exc;
  try {
    if (a.data_file.empty() == a.log_file.empty()) {
      std::cerr << "exc-fit-joints: give --data CSV or --from-log LOG\n";
      return 2;
    }
    if (a.report.empty())
      a.report = std::filesystem::path(a.machine_file).replace_extension(".fit-joints.json").string();
    const std::string input = a.data_file.empty() ? a.log_file : a.data_file;
    const std::string input_role =
        a.data_file.empty() ? "the sweep log (--from-log)" : "the data file (--data)";
    // An output over an input loses it (a report over the sweeps): refused before anything is read.
    try {
      calib::refuse_outputs_over_inputs(
          {{input_role, input}, {"the machine file", a.machine_file}},
          {{"--report", a.report}, {"the machine file's backup", a.machine_file + ".bak"}});
      calib::refuse_outputs_over_inputs({{input_role, input}}, {{"--machine", a.machine_file}});
    } catch (const calib::OutputError& e) {
      std::cerr << "exc-fit-joints: " << e.what() << "; nothing written\n";
      return 2;
    }
    const core::MachineConfig machine = core::load_machine_config(a.machine_file);
    calib::StateRowReport log_report;
    const calib::SweepData data = a.log_file.empty()
                                      ? calib::load_sweep_data(a.data_file)
                                      : calib::load_sweep_log(a.log_file, a.log_options, &log_report);
    for (const std::string& d : log_report.dropped) std::cout << "left out: " << d << "\n";
    const calib::JointFitResult r = calib::fit_joints(data, machine, a.o);
    std::cout << calib::format_joint_report(r);
    for (const std::string& g : r.goals_missed) std::cerr << "exc-fit-joints: goal missed: " << g << "\n";
    if (a.dry_run) {
      std::cout << "dry run: nothing written\n";
      return 0;
    }
    core::MachineConfig out = calib::apply_joint_fit(machine, r, data.sha256_hex, calib::utc_date_today());
    if (!a.keep_gains) {
      // The gains follow the model just fitted (the keys set by hand stay, named in the file).
      const calib::PlantModel plant = calib::valve_model_from(out);
      const calib::DerivedGains d = calib::derive_gains(plant, out);
      std::cout << calib::format_derivation(plant, d);
      out = calib::apply_derived_gains(out, d);
    }
    // Every output prepared before anything is replaced (the report's temporary written, the
    // machine file's directory writable), then the machine file, then the report.
    try {
      nlohmann::json rep = calib::to_json(r, data.label, data.sha256_hex);
      rep["joint_model_provenance"] =
          calib::to_json(calib::joint_model_provenance(r, data.sha256_hex, out.provenance.date));
      calib::PreparedFile report_file(a.report, rep.dump(2) + "\n");
      calib::check_writable(a.machine_file);
      core::save_machine_config(out, a.machine_file);
      try {
        report_file.commit();
      } catch (const std::system_error& e) {
        std::cerr << "exc-fit-joints: " << a.machine_file
                  << " was written, but the report was not: " << e.what() << "\n";
        return 3;
      }
    } catch (const std::system_error& e) {
      std::cerr << "exc-fit-joints: " << e.what() << "; " << a.machine_file << " is unchanged\n";
      return 3;
    }
    std::cout << "wrote " << a.machine_file << " (previous version kept as " << a.machine_file << ".bak) and "
              << a.report << "\n";
    if (!a.no_plots) {
      std::filesystem::path dir = std::filesystem::path(a.report).parent_path();
      if (dir.empty()) dir = ".";
      std::cout << calib::draw_plots("joints", a.report, dir) << "\n";
    }
    return 0;
  } catch (const calib::DataError& e) {
    std::cerr << e.what() << "\n";
  } catch (const core::ConfigError& e) {
    std::cerr << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "exc-fit-joints: " << e.what() << "\n";
  }
  std::cerr << "exc-fit-joints: nothing written\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace exc;
  CLI::App app{"exc-fit-joints: omega_m(theta) and v_n(p) per joint and direction (Eq. 9-10)"};
  app.require_subcommand(0, 1);
  FitArgs fa;
  add_fit_options(app, fa);
  DeriveArgs da;
  CLI::App* dv = add_derive_command(app, da);
  CollectArgs ca;
  CLI::App* c = add_collect_command(app, ca);
  TimingArgs ta;
  CLI::App* ct = add_collect_timing_command(app, ta);
  FitTimingArgs fta;
  CLI::App* ft = add_fit_timing_command(app, fta);
  // Strict numbers and exit 2 on a usage error (exc_cli; CLI11_PARSE took "1e30" for --seed).
  if (const int code = exc::cli::parse_or_exit(app, argc, argv, "exc-fit-joints"); code >= 0) return code;
  if (dv->parsed()) return derive(da.machine_file, da.out, da.dry_run);
  if (ct->parsed() || ft->parsed()) {
    try {
      return ct->parsed() ? collect_timing(ta) : fit_timing(fta);
    } catch (const calib::DataError& e) {
      std::cerr << e.what() << "\nexc-fit-joints: nothing written\n";
    } catch (const std::exception& e) {
      std::cerr << "exc-fit-joints: " << e.what() << "\nexc-fit-joints: nothing written\n";
    }
    return 1;
  }
  if (c->parsed()) {
    try {
      return collect(ca);
    } catch (const std::exception& e) {
      std::cerr << "exc-fit-joints: " << e.what() << "\n";
      return 1;
    }
  }
  if (fa.machine_file.empty()) {
    std::cerr << "exc-fit-joints: --machine is required (or: exc-fit-joints collect ...)\n";
    return 2;
  }
  return fit(fa);
}
