// Commissioning a plant nobody has calibrated (docs/OVERVIEW.md "exc-bench output"): both
// calibration procedures through the in-process daemon, exactly as the CLIs run them against
// excavatord over LCM (the same collect_arm / collect_sweeps over a MachineLink), then the solve
// and the fit, and the calibrated machine file with per-section provenance.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "bench.hpp"
#include "commission.hpp"
#include "exc/calib/data_file.hpp"
#include "exc/calib/gain_design.hpp"
#include "exc/calib/report.hpp"

#ifndef EXC_SOURCE_DIR
#define EXC_SOURCE_DIR ""
#endif
#ifndef EXC_BENCH_MACHINE_DIR
#define EXC_BENCH_MACHINE_DIR "/usr/share/excavatord/machines"
#endif

namespace exc::bench {
namespace {

std::string slurp(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A collect procedure's operator on the simulated machine: nobody types; messages are dropped.
class SilentOperator final : public calib::Operator {
 public:
  void say(const std::string&) override {}
  std::optional<std::string> ask(const std::string&) override { return std::nullopt; }
};

}  // namespace

core::MachineConfig installer_nominal(const sim::PlantConfig& plant, const core::MachineConfig& base) {
  core::MachineConfig m = base;
  m.name = plant.name;
  m.description =
      "installer's nominal file for plant " + plant.name + " (catalogue lengths, sensors as mounted)";
  m.provenance = core::Provenance{};
  m.provenance.date = calib::utc_date_today();
  for (std::size_t i = 0; i < 4; ++i) {
    core::SensorMapping& s = m.sensors.sensor[i];
    s.source_address = plant.sensors[i].address;
    s.axis =
        plant.sensors[i].axis == sim::SensorAxis::kPitch ? core::SlopeAxis::kPitch : core::SlopeAxis::kRoll;
    s.sign = plant.sensors[i].sign;
  }
  const sim::SimBus bus(plant, 1);
  const core::ArmParameters t = bus.true_arm_parameters();
  auto catalogue = [](double x) { return std::round(x * 10.0) / 10.0; };
  const double scale = catalogue(t.l1_m) / base.arm.l1_m;
  m.arm.l1_m = catalogue(t.l1_m);
  m.arm.l2_m = catalogue(t.l2_m);
  m.arm.bucket_tip_m = catalogue(t.bucket_tip_m);
  m.arm.alpha1_rad = m.arm.alpha2_rad = m.arm.alpha3_rad = 0.0;
  const core::JointLimits stroke = bus.true_joint_limits();
  for (Eigen::Index j = 0; j < 3; ++j) {
    const double range = stroke.upper[j] - stroke.lower[j];
    m.limits.joints.lower[j] = stroke.lower[j] + 0.05 * range;
    m.limits.joints.upper[j] = stroke.upper[j] - 0.05 * range;
  }
  m.limits.workspace.z_min_m *= scale;
  m.limits.workspace.z_max_m *= scale;
  m.limits.workspace.x_min_m *= scale;
  m.limits.workspace.x_max_m *= scale;
  core::validate_machine_config(m);
  return m;
}

bool is_nominal(const core::MachineConfig& m) {
  return m.provenance.source == "nominal" && m.provenance.arm.source == "nominal" &&
         m.provenance.joint_model.source == "nominal";
}

Commissioning commission(const sim::PlantConfig& plant, const core::MachineConfig& nominal_file,
                         std::uint64_t seed) {
  const std::int64_t t0 = monotonic_ns();
  // What kind of inclinometer is mounted is the installer's knowledge, like its address: a nominal
  // file given for a plant whose sensors are accelerometer-only says so (sensors.*.model).
  core::MachineConfig nominal = nominal_file;
  if (plant.inclinometer.model == sim::InclinometerModel::kAccelerometer) {
    for (core::SensorMapping& s : nominal.sensors.sensor) s.model = core::SensorModel::kAccelerometer;
  }
  Commissioning c;
  c.nominal = nominal;
  const std::string date = calib::utc_date_today();
  const sim::PlantConfig air = without_soil(plant);
  {  // Procedure 1: the arm, on the nominal file.
    LockstepRig rig(air, nominal, seed);
    RigLink link(rig);
    calib::PlanOptions po;
    po.poses = 8;
    po.bucket_poses = 4;
    const calib::Plan plan = calib::plan_poses(nominal, po);
    calib::ArmCollectOptions ao;
    ao.drive = true;
    ao.sim_truth = true;
    ao.seed = seed + 1000;
    SilentOperator op;
    c.arm = calib::collect_arm(link, nominal, plan, ao, op);
    if (!c.arm.complete)
      throw std::runtime_error("commission: exc-calibrate-arm collect stopped: " + c.arm.reason);
    c.arm_csv = calib::to_csv(c.arm.data);
    c.arm.data.sha256_hex = calib::sha256_hex(c.arm_csv);
    c.arm_fit = calib::calibrate_arm(c.arm.data, nominal);
    if (!c.arm_fit.usable)
      throw std::runtime_error("commission: exc-calibrate-arm solve found no usable solution");
    c.calibrated = calib::apply_arm_calibration(nominal, c.arm_fit, c.arm.data.sha256_hex, date);
  }
  {  // Procedure 2: the joints, on the arm-calibrated file (theta as the daemon will compute it).
    LockstepRig rig(air, c.calibrated, seed + 1);
    RigLink link(rig);
    c.sweeps = calib::collect_sweeps(link, c.calibrated, calib::SweepCollectOptions{});
    if (!c.sweeps.complete)
      throw std::runtime_error("commission: exc-fit-joints collect stopped: " + c.sweeps.reason);
    c.sweeps_csv = calib::to_csv(c.sweeps.data);
    c.sweeps.data.sha256_hex = calib::sha256_hex(c.sweeps_csv);
    c.joint_fit = calib::fit_joints(c.sweeps.data, c.calibrated);
    c.calibrated = calib::apply_joint_fit(c.calibrated, c.joint_fit, c.sweeps.data.sha256_hex, date);
    // As exc-fit-joints does after its fit: every gain from the model just identified.
    c.calibrated = calib::rederive_gains(c.calibrated);
  }
  {  // Procedure 3: the valves' timing, on the joint-fitted file (its dead zones place the staircases).
    LockstepRig rig(air, c.calibrated, seed + 2);
    RigLink link(rig);
    c.timing = calib::collect_timing(link, c.calibrated, calib::TimingCollectOptions{});
    if (!c.timing.complete)
      throw std::runtime_error("commission: exc-fit-joints collect-timing stopped: " + c.timing.reason);
    c.timing_csv = calib::to_csv(c.timing.data);
    c.timing.data.sha256_hex = calib::sha256_hex(c.timing_csv);
    try {
      c.timing_fit = calib::fit_valve_timing(c.timing.data, c.calibrated);
      c.calibrated = calib::apply_valve_timing(c.calibrated, c.timing_fit, c.timing.data.sha256_hex, date);
      // As exc-fit-joints fit-timing does: the gains from the timing just identified.
      c.calibrated = calib::rederive_gains(c.calibrated);
    } catch (const calib::DataError& e) {
      // The data the fit refused, kept for a look (as collect-timing would have written it); the
      // file keeps its nominal valve timing and says why in provenance.valves.note.
      const std::filesystem::path kept =
          std::filesystem::temp_directory_path() / ("excavatord-refused-timing-" + plant.name + ".csv");
      calib::write_file_atomically(kept.string(), c.timing_csv);
      c.timing_refusal = std::string(e.what()) + " (the data: " + kept.string() + ")";
      c.calibrated.provenance.valves.note =
          "fit-timing refused, nominal timing kept: " + std::string(e.what());
      std::cerr << "exc-bench: commission: exc-fit-joints fit-timing refused: " << c.timing_refusal
                << "; the valve timing stays nominal\n";
    }
  }
  c.calibrated.description = nominal.description + " (commissioned by exc-bench on plant " + plant.name + ")";
  core::validate_machine_config(c.calibrated);
  c.wall_s = static_cast<double>(monotonic_ns() - t0) * 1e-9;
  return c;
}

void write_commissioning(const Commissioning& c, const std::string& out_file) {
  const std::filesystem::path out(out_file);
  const std::string stem = (out.parent_path() / out.stem()).string();
  calib::write_file_atomically(stem + ".arm.csv", c.arm_csv);
  calib::write_file_atomically(stem + ".sweeps.csv", c.sweeps_csv);
  calib::write_file_atomically(stem + ".timing.csv", c.timing_csv);
  core::save_machine_config(c.calibrated, out);
}

std::string commission_key_note() {
  return "cache key: sha256 of the plant file, the nominal file, the seed and the exc-bench executable "
         "(sha256 " +
         code_digest().substr(0, 16) + ")";
}

const Commissioning& commissioning_for(const std::string& plant_file, const std::string& nominal_file,
                                       std::uint64_t seed) {
  static std::map<std::tuple<std::string, std::string, std::uint64_t>, std::unique_ptr<Commissioning>> cache;
  auto& slot = cache[{plant_file, nominal_file, seed}];
  if (!slot) {
    slot = std::make_unique<Commissioning>(
        commission(load_plant_source(plant_file), core::load_machine_config(nominal_file), seed));
  }
  return *slot;
}

const std::string& code_digest() {
  // The commissioning's result depends on the code that ran it (the calibration tools, the daemon's
  // loop, the plant): a file commissioned by an older build must not be reused. The running
  // executable's bytes stand for all of it (exc-bench links every room statically).
  static const std::string digest = [] {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("commission cache: cannot find the running executable (/proc/self/exe)");
    return calib::sha256_hex(slurp(exe.string()));
  }();
  return digest;
}

std::string commissioned_machine_file(const std::string& plant_file, const std::string& nominal_file,
                                      std::uint64_t seed, std::string& log) {
  const std::string key = calib::sha256_hex(slurp(plant_file) + '\0' + slurp(nominal_file) + '\0' +
                                            std::to_string(seed) + '\0' + code_digest());
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "excavatord-commission";
  const std::filesystem::path file = dir / (key.substr(0, 16) + ".yaml");
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) {
    try {
      (void)core::load_machine_config(file);
      log = "machine file " + file.string() + " (commissioned earlier from " + nominal_file +
            " on this plant by this exc-bench, cached; " + commission_key_note() + ")";
      return file.string();
    } catch (const core::ConfigError&) {
      // A damaged cache entry: commission again.
    }
  }
  std::filesystem::create_directories(dir);
  const Commissioning& c = commissioning_for(plant_file, nominal_file, seed);
  write_commissioning(c, file.string());
  log = "machine file " + file.string() + " (commissioned now from " + nominal_file + " on this plant in " +
        fmt(c.wall_s, 1) + " s; " + commission_key_note() + ")";
  return file.string();
}

std::string find_machine_file(const std::string& plant_name) {
  namespace fs = std::filesystem;
  const std::string file = plant_name + ".yaml";
  const std::string source_dir = EXC_SOURCE_DIR;
  for (const std::string& dir : {source_dir.empty() ? std::string() : source_dir + "/config/machines",
                                 std::string(EXC_BENCH_MACHINE_DIR)}) {
    if (dir.empty()) continue;
    std::error_code ec;
    if (fs::is_regular_file(fs::path(dir) / file, ec)) return (fs::path(dir) / file).string();
  }
  return {};
}

}  // namespace exc::bench
