// exc-fit-joints: the equivalent joint models of Eq. (9) from constant-duty runs (Section III-B).
//
//   exc-fit-joints --machine M.yaml --data SWEEPS.csv [--report R.json] [--p-ref 0.6] [--no-plots]
//   exc-fit-joints --machine M.yaml --from-log EXC_STATE.lcmlog [--drop-interrupted] ...
//     (an lcm-logger file of the daemon's calibration sweep tasks: calib/README.md)
//
// Exit codes: 0 done; 1 bad input (usage, data, machine file: nothing written); 3 writing failed
// (the previous machine file is intact).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>

#include "exc/calib/joint_fit.hpp"
#include "exc/calib/report.hpp"
#include "exc_cli.hpp"

int main(int argc, char** argv) {
  using namespace exc;
  CLI::App app{"exc-fit-joints: omega_m(theta) and v_n(p) per joint and direction (Eq. 9-10)"};
  std::string machine_file, data_file, log_file, report;
  bool no_plots = false, dry_run = false;
  calib::StateRowOptions log_options;
  calib::JointFitOptions o;
  app.add_option("--machine", machine_file, "machine file to update (atomically; FILE.bak keeps the old one)")
      ->required();
  CLI::Option* data_opt = app.add_option("--data", data_file, "sweep CSV (calib/README.md)");
  CLI::Option* log_opt = app.add_option("--from-log", log_file,
                                        "lcm-logger file with the EXC_STATE of the daemon's sweep tasks");
  data_opt->excludes(log_opt);
  log_opt->excludes(data_opt);
  app.add_flag("--drop-interrupted", log_options.drop_interrupted,
               "--from-log: leave out sweeps a fault or a stop ended (default: refuse the log)");
  app.add_option("--report", report, "JSON statistics (default: MACHINE.fit-joints.json)");
  app.add_option("--p-ref", o.p_ref, "reference duty of stage 1")->check(CLI::Range(0.05, 1.0));
  app.add_option("--transient-s", o.transient_s, "dropped after each change of duty [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-plots", no_plots, "do not draw the PNGs");
  app.add_flag("--dry-run", dry_run, "fit and report, write nothing");
  // Strict numbers and exit 2 on a usage error (exc_cli; CLI11_PARSE took "1e30" for --seed).
  if (const int code = exc::cli::parse_or_exit(app, argc, argv, "exc-fit-joints"); code >= 0) return code;
  try {
    const core::MachineConfig machine = core::load_machine_config(machine_file);
    if (data_file.empty() == log_file.empty()) {
      std::cerr << "exc-fit-joints: give --data CSV or --from-log LOG\n";
      return 2;
    }
    calib::StateRowReport log_report;
    const calib::SweepData data = log_file.empty()
                                      ? calib::load_sweep_data(data_file)
                                      : calib::load_sweep_log(log_file, log_options, &log_report);
    for (const std::string& d : log_report.dropped) std::cout << "left out: " << d << "\n";
    const calib::JointFitResult r = calib::fit_joints(data, machine, o);
    std::cout << calib::format_joint_report(r);
    if (report.empty())
      report = std::filesystem::path(machine_file).replace_extension(".fit-joints.json").string();
    if (dry_run) {
      std::cout << "dry run: nothing written\n";
      return 0;
    }
    const core::MachineConfig out =
        calib::apply_joint_fit(machine, r, data.sha256_hex, calib::utc_date_today());
    try {
      core::save_machine_config(out, machine_file);
      nlohmann::json rep = calib::to_json(r, data.label, data.sha256_hex);
      rep["joint_model_provenance"] =
          calib::to_json(calib::joint_model_provenance(r, data.sha256_hex, out.provenance.date));
      calib::write_file_atomically(report, rep.dump(2) + "\n");
    } catch (const std::system_error& e) {
      std::cerr << "exc-fit-joints: " << e.what() << "\n";
      return 3;
    }
    std::cout << "wrote " << machine_file << " (previous version kept as " << machine_file << ".bak) and "
              << report << "\n";
    if (!no_plots) {
      std::filesystem::path dir = std::filesystem::path(report).parent_path();
      if (dir.empty()) dir = ".";
      std::cout << calib::draw_plots("joints", report, dir) << "\n";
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
