// exc-calib-sim-data: calibration data from a simulated plant, and the accuracy figures of a
// calibrated machine file (a bench tool for the simulated machine; on a real one the data come
// from `collect`).
//
//   exc-calib-sim-data arm      --plant P.yaml --machine M.yaml --out ARM.csv [--poses N --bucket-poses M]
//   exc-calib-sim-data sweeps   --plant P.yaml --machine M.yaml --out SWEEPS.csv
//   exc-calib-sim-data evaluate --plant P.yaml --machine CALIBRATED.yaml [--nominal NOMINAL.yaml]
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>
#include <numbers>

#include "exc/calib/report.hpp"
#include "exc_cli.hpp"
#include "sim_collect.hpp"

int main(int argc, char** argv) {
  using namespace exc;
  CLI::App app{
      "exc-calib-sim-data: calibration data from the simulated plant, and a calibration's accuracy figures"};
  app.require_subcommand(1);
  std::string plant, machine_file, out, nominal_file;
  int poses = 10, bucket_poses = 4, tip_poses = 50;
  double noise_m = 0.002, p_ref = 0.6;
  std::uint64_t seed = 1;
  for (CLI::App* s : {app.add_subcommand("arm", "poses and displacements (truth + noise)"),
                      app.add_subcommand("sweeps", "constant-duty runs per joint and direction"),
                      app.add_subcommand("evaluate", "errors of a machine file against the plant's truth")}) {
    s->add_option("--plant", plant, "plant file (sim/plants/*.yaml)")->required();
    s->add_option("--machine", machine_file, "machine file")->required();
    s->add_option("--seed", seed, "seed of the plant's noise and of the measurement noise");
  }
  CLI::App* arm = app.get_subcommand("arm");
  arm->add_option("--out", out, "data CSV")->required();
  arm->add_option("--poses", poses, "stick-end poses");
  arm->add_option("--bucket-poses", bucket_poses, "tip poses");
  arm->add_option("--noise-m", noise_m, "displacement noise per component [m]");
  CLI::App* sw = app.get_subcommand("sweeps");
  sw->add_option("--out", out, "sweep CSV")->required();
  sw->add_option("--p-ref", p_ref, "reference duty");
  CLI::App* ev = app.get_subcommand("evaluate");
  ev->add_option("--nominal", nominal_file, "the nominal file, for comparison");
  ev->add_option("--tip-poses", tip_poses, "random still poses for tip_error_mean_m");
  // Strict numbers and exit 2 on a usage error (exc_cli; CLI11_PARSE took "1e30" for --seed).
  if (const int code = exc::cli::parse_or_exit(app, argc, argv, "exc-calib-sim-data"); code >= 0) return code;
  try {
    const core::MachineConfig m = core::load_machine_config(machine_file);
    sim::SimBus bus(calib::testing::plant_without_soil(plant), seed);
    if (arm->parsed()) {
      calib::PlanOptions po;
      po.poses = poses;
      po.bucket_poses = bucket_poses;
      const calib::Plan plan = calib::plan_poses(m, po);
      const calib::ArmData d = calib::testing::collect_arm_data(bus, m, plan, noise_m, seed);
      calib::write_file_atomically(out, calib::to_csv(d));
      std::cout << "wrote " << out << ": " << d.poses.size() << " poses, " << d.pairs.size()
                << " displacements\n";
      return 0;
    }
    if (sw->parsed()) {
      const std::vector<double> levels{0.1,  0.14, 0.18, 0.22, 0.26, 0.3, 0.34,
                                       0.38, 0.45, 0.52, 0.7,  0.85, 1.0};
      const calib::SweepData d = calib::testing::collect_sweeps(bus, m, p_ref, levels);
      calib::write_file_atomically(out, calib::to_csv(d));
      std::cout << "wrote " << out << ": " << d.samples.size() << " samples, "
                << static_cast<double>(bus.now_ns()) * 1e-9 << " s simulated\n";
      return 0;
    }
    constexpr double kDeg = std::numbers::pi / 180.0;
    const core::ArmParameters t = bus.true_arm_parameters();
    nlohmann::json j;
    auto errors = [&](const core::MachineConfig& c, const char* prefix) {
      const std::string p = prefix;
      j[p + "l1_error_m"] = std::abs(c.arm.l1_m - t.l1_m);
      j[p + "l2_error_m"] = std::abs(c.arm.l2_m - t.l2_m);
      j[p + "alpha1_error_deg"] = std::abs(c.arm.alpha1_rad - t.alpha1_rad) / kDeg;
      j[p + "alpha2_error_deg"] = std::abs(c.arm.alpha2_rad - t.alpha2_rad) / kDeg;
      j[p + "alpha3_error_deg"] = std::abs(c.arm.alpha3_rad - t.alpha3_rad) / kDeg;
      j[p + "bucket_tip_error_m"] = std::abs(c.arm.bucket_tip_m - t.bucket_tip_m);
      j[p + "tip_error_mean_m"] = calib::testing::tip_error_mean(bus, c, c.arm, tip_poses, seed + 100);
    };
    errors(m, "");
    if (!nominal_file.empty()) errors(core::load_machine_config(nominal_file), "nominal_");
    std::cout << j.dump(2) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "exc-calib-sim-data: " << e.what() << "\n";
    return 1;
  }
}
