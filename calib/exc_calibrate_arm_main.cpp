// exc-calibrate-arm: the arm's kinematic parameters from measured displacements (Section III-A).
//
//   exc-calibrate-arm solve --machine M.yaml --data D.csv [--report R.json] [--no-plots] ...
//   exc-calibrate-arm plan  --machine M.yaml [--poses N] [--bucket-poses M] [--out PLAN.csv]
//   exc-calibrate-arm collect --machine M.yaml --key KEY --out D.csv [--plan PLAN.csv] [--sim-truth] ...
//
// Exit codes: 0 done; 1 bad input (usage, data, machine file: nothing written); 2 the solver gave
// no usable solution (nothing written); 3 writing failed (the previous machine file is intact);
// 4 collect stopped before the last pose (fault, operator, Ctrl-C: the poses so far are kept in
// D.csv.partial, the machine was sent neutral and disabled).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <numbers>

#include "exc/calib/arm_calibration.hpp"
#include "exc/calib/collect.hpp"
#include "exc/calib/lcm_link.hpp"
#include "exc/calib/report.hpp"
#include "exc/lcm/channels.hpp"
#include "exc/lcm/url_check.hpp"
#include "exc_cli.hpp"

namespace {

using namespace exc;
constexpr double kDeg = std::numbers::pi / 180.0;

int solve(const std::string& machine_file, const std::string& data_file, std::string report, bool plots,
          bool dry_run, const calib::ArmCalibrationOptions& options) {
  const core::MachineConfig machine = core::load_machine_config(machine_file);
  const calib::ArmData data = calib::load_arm_data(data_file);
  const calib::ArmCalibrationResult r = calib::calibrate_arm(data, machine, options);
  std::cout << calib::format_arm_report(r);
  if (!r.usable) {
    std::cerr << "exc-calibrate-arm: no usable solution; " << machine_file << " is unchanged\n";
    return 2;
  }
  if (report.empty())
    report = std::filesystem::path(machine_file).replace_extension(".calibrate-arm.json").string();
  const nlohmann::json j = calib::to_json(r, data.label, data.sha256_hex);
  if (dry_run) {
    std::cout << "dry run: " << machine_file << " and " << report << " not written\n";
    return 0;
  }
  const core::MachineConfig out =
      calib::apply_arm_calibration(machine, r, data.sha256_hex, calib::utc_date_today());
  try {
    core::save_machine_config(out, machine_file);
    calib::write_file_atomically(report, j.dump(2) + "\n");
  } catch (const std::system_error& e) {
    std::cerr << "exc-calibrate-arm: " << e.what() << "\n";
    return 3;
  }
  std::cout << "wrote " << machine_file << " (previous version kept as " << machine_file << ".bak) and "
            << report << "\n";
  if (plots) {
    std::filesystem::path dir = std::filesystem::path(report).parent_path();
    if (dir.empty()) dir = ".";
    std::cout << calib::draw_plots("arm", report, dir) << "\n";
  }
  return 0;
}

int plan(const std::string& machine_file, const calib::PlanOptions& po, const std::string& out) {
  const core::MachineConfig machine = core::load_machine_config(machine_file);
  const calib::Plan p = calib::plan_poses(machine, po);
  const std::string csv = calib::plan_to_csv(p);
  if (out.empty() || out == "-") {
    std::cout << csv;
  } else {
    calib::write_file_atomically(out, csv);
    std::cout << "wrote " << out << " (" << p.poses.size() << " poses)\n";
  }
  std::cerr << "predicted standard deviations with " << po.sigma_m * 1000 << " mm measurements:";
  for (int i = 0; i < calib::kArmParams; ++i) {
    const double v = p.predicted_stddev[static_cast<std::size_t>(i)];
    std::cerr << " " << calib::kArmParamNames[static_cast<std::size_t>(i)] << " "
              << (i >= 2 && i <= 4 ? v / kDeg : v);
  }
  std::cerr << "\n";
  return 0;
}

struct CollectArgs {
  std::string plan_file, out, key_file, client_id = "exc-calibrate-arm", lcm_url = exc::lcm::kDefaultUrl;
  bool sim_truth = false, drive = false;
  calib::ArmCollectOptions o;
};

int collect(const std::string& machine_file, const calib::PlanOptions& po, CollectArgs a) {
  const core::MachineConfig machine = core::load_machine_config(machine_file);
  const calib::Plan plan =
      a.plan_file.empty() ? calib::plan_poses(machine, po) : calib::load_plan(a.plan_file);
  a.o.sim_truth = a.sim_truth;
  a.o.drive = a.drive || a.sim_truth;  // the simulated machine: the tool drives itself
  calib::LcmSession session = calib::open_lcm_link(a.key_file, a.lcm_url, a.client_id);
  calib::LcmMachineLink& link = *session.link;
  const std::string partial = a.out + ".partial";
  calib::StreamOperator op(std::cin, std::cout);
  std::cout << "collect: " << plan.poses.size() << " poses through " << link.describe() << "; "
            << (a.o.drive ? "the tool drives the arm (joint teleop)"
                          : "the operator brings the arm to each pose")
            << ", displacements " << (a.o.sim_truth ? "from EXC_SIM_TRUTH + noise" : "typed by the operator")
            << "\n";
  const calib::ArmCollectResult r = calib::collect_arm(
      link, machine, plan, a.o, op, &calib::stop_requested(),
      [&](const calib::ArmData& d) { calib::write_file_atomically(partial, calib::to_csv(d)); });
  if (!r.complete) {
    std::cerr << "exc-calibrate-arm: collect stopped: " << r.reason << "; machine sent neutral and disabled; "
              << r.data.poses.size() << " of " << r.poses_planned << " poses kept in "
              << (r.data.poses.empty() ? std::string("(none)") : partial) << "\n";
    return 4;
  }
  // The one atomic save, not a rename of the .partial file: a.out is checked like every output.
  calib::write_file_atomically(a.out, calib::to_csv(r.data));
  std::filesystem::remove(partial);
  std::cout << "wrote " << a.out << ": " << r.data.poses.size() << " poses, " << r.data.pairs.size()
            << " displacements in " << r.seconds << " s; next: exc-calibrate-arm solve --machine "
            << machine_file << " --data " << a.out << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "exc-calibrate-arm: l1, l2, alpha1..3 and the bucket tip from measured displacements (Eq. 7-8)"};
  app.require_subcommand(1);
  std::string machine_file, data_file, report, loss = "huber", out;
  bool no_plots = false, dry_run = false;
  calib::ArmCalibrationOptions options;
  calib::PlanOptions po;

  CLI::App* s = app.add_subcommand("solve", "calibrate: update the machine file from a data file");
  s->add_option("--machine", machine_file, "machine file to update (atomically; FILE.bak keeps the old one)")
      ->required();
  s->add_option("--data", data_file, "calibration data CSV (calib/README.md)")->required();
  s->add_option("--report", report, "JSON statistics (default: MACHINE.calibrate-arm.json)");
  s->add_option("--sigma-m", options.sigma_m, "standard deviation of a displacement component [m]")
      ->check(CLI::PositiveNumber);
  s->add_option("--loss", loss, "robust loss: huber | cauchy | none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  s->add_option("--starts", options.starts, "number of starts (nominal + random)")
      ->check(CLI::Range(1, 1000));
  s->add_option("--seed", options.seed, "seed of the random starts");
  s->add_flag("--no-plots", no_plots, "do not draw the PNGs");
  s->add_flag("--dry-run", dry_run, "solve and report, write nothing");

  CLI::App* p = app.add_subcommand("plan", "propose well-spread poses inside the soft limits");
  p->add_option("--machine", machine_file, "machine file (nominal values, soft limits)")->required();
  p->add_option("--poses", po.poses, "stick-end poses")->check(CLI::Range(3, 100));
  p->add_option("--bucket-poses", po.bucket_poses, "bucket-tip poses (0 or >= 3)")->check(CLI::Range(0, 30));
  p->add_option("--out", out, "plan CSV (default: standard output)");

  CollectArgs ca;
  calib::PlanOptions cpo;
  CLI::App* c =
      app.add_subcommand("collect", "take the poses through the running daemon (LCM) into a data file");
  c->add_option("--machine", machine_file, "machine file (nominal values, soft limits)")->required();
  c->add_option("--out", ca.out, "data CSV to write (D.csv.partial while collecting)")->required();
  c->add_option("--key", ca.key_file, "this station's key file (as exc-teleop --key)")->required();
  c->add_option("--client-id", ca.client_id, "client id the key belongs to");
  c->add_option("--lcm", ca.lcm_url, "LCM URL of the daemon")->check(exc::lcm::lcm_url_validator());
  c->add_option("--plan", ca.plan_file, "plan CSV (default: plan --poses/--bucket-poses now)");
  c->add_option("--poses", cpo.poses, "without --plan: stick-end poses")->check(CLI::Range(3, 100));
  c->add_option("--bucket-poses", cpo.bucket_poses, "without --plan: bucket-tip poses")
      ->check(CLI::Range(0, 30));
  c->add_flag("--sim-truth", ca.sim_truth,
              "simulated machine: displacements from EXC_SIM_TRUTH + noise, and the tool drives the arm");
  c->add_flag("--drive", ca.drive, "the tool drives the arm by joint teleop (a position loop on EXC_STATE)");
  c->add_option("--noise-m", ca.o.noise_m, "--sim-truth: displacement noise per component [m]")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--seed", ca.o.seed, "--sim-truth: seed of that noise");

  // Strict numbers and exit 2 on a usage error (exc_cli; CLI11_PARSE took "1e30" for --seed).
  if (const int code = exc::cli::parse_or_exit(app, argc, argv, "exc-calibrate-arm"); code >= 0) return code;
  options.loss = loss == "huber" ? calib::RobustLoss::kHuber
                                 : (loss == "cauchy" ? calib::RobustLoss::kCauchy : calib::RobustLoss::kNone);
  try {
    if (s->parsed()) return solve(machine_file, data_file, report, !no_plots, dry_run, options);
    if (c->parsed()) return collect(machine_file, cpo, ca);
    return plan(machine_file, po, out);
  } catch (const calib::DataError& e) {
    std::cerr << e.what() << "\n";
  } catch (const core::ConfigError& e) {
    std::cerr << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "exc-calibrate-arm: " << e.what() << "\n";
  }
  std::cerr << "exc-calibrate-arm: nothing written\n";
  return 1;
}
