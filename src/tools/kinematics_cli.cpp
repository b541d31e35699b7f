// exc-kinematics: Eq. (1) (sensor angles -> joint angles), Eq. (2) and the bucket geometry
// (joint angles -> stick end, tip, bucket angle), and the analytic inverse kinematics, over the
// parameters of one machine file.
#include "kinematics_cli.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <string_view>
#include <vector>

#include "exc/core/arm_model.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"
#include "exc_cli.hpp"

namespace exc::tools {

namespace {

using core::ArmPose;
using core::JointVector;
using core::MachineConfig;
using core::SensorAngles;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr std::array<const char*, 3> kJoints{"boom", "stick", "bucket"};
constexpr std::array<const char*, 4> kSensors{"boom", "stick", "bucket", "cab"};

/// A well-formed request the machine cannot satisfy (unreachable, outside limits).
struct TargetError {
  std::string message;
};

std::string num(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

template <class Vec>
std::vector<double> values(const Vec& v) {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

struct Options {
  std::string command;  ///< fk | ik
  std::string machine;
  std::vector<double> phi;        ///< 4 values or none
  std::vector<double> theta;      ///< 3 values or none
  std::vector<double> tip;        ///< 2 values or none
  std::vector<double> stick_end;  ///< 2 values or none
  double bucket_angle = 0.0;
  double cab = 0.0;
  bool cab_given = false;
  bool deg = false;
  bool json = false;
};

constexpr const char* kSynopsis =
    R"(exc-kinematics: where is the bucket for these sensor readings, and the reverse.

  exc-kinematics fk --machine FILE --phi PHI1 PHI2 PHI3 PHI4 [--deg] [--json]
  exc-kinematics fk --machine FILE --theta THETA1 THETA2 THETA3 [--cab PHI4] [--deg] [--json]
  exc-kinematics ik --machine FILE (--tip X Z | --stick-end X Z) --bucket-angle A [--cab PHI4]
                    [--deg] [--json]

fk   --phi: inclinometer angles boom, stick, bucket, cab, already in the arm plane and sign of
     Eq. (1) (phi_i = sign * reading of the configured axis) -> joint angles (Eq. 1), stick end
     (Eq. 2), bucket tip and bucket angle. --theta: joint angles -> the same, plus the phi the
     sensors would read with the cab at --cab (default 0: level).
ik   bucket tip (or stick end) x z in S0 and bucket angle to the horizontal -> joint angles (the
     branch the machine reaches, joint limits checked) and the phi the sensors would read.

Units: metres; angles in radians, or degrees with --deg (inputs and printed angles). Frame S0:
origin at the boom foot pin, x forward, z up (docs/FRAMES.md). --json prints one JSON object in
SI units (m, rad) whatever --deg says.
)";

constexpr const char* kExitStatus =
    "Exit status: 0 success; 1 no solution (unreachable target, or a solution outside the joint\n"
    "limits); 2 bad arguments, or an unreadable or invalid machine file.";

/// The command line of both subcommands, bound to `o`.
void build(CLI::App& app, Options& o) {
  cli::configure(app, "exc-kinematics");
  app.description(kSynopsis);
  app.footer(kExitStatus);
  app.require_subcommand(1, 1);
  CLI::App* fk = app.add_subcommand("fk", "forward kinematics: sensor or joint angles -> the arm's pose");
  CLI::App* ik = app.add_subcommand("ik", "inverse kinematics: bucket tip or stick end -> joint angles");
  for (CLI::App* sub : {fk, ik}) {
    cli::add_text(*sub, "--machine", o.machine, "FILE", "machine file (config/machines/*.yaml)")->required();
    cli::add_switch(*sub, "--deg", o.deg, "angles in and out in degrees (default: radians)");
    cli::add_switch(*sub, "--json", o.json, "print one JSON object in SI units (m, rad)");
    cli::add_number(
        *sub, "--cab", o.cab, cli::Range{}, "PHI4",
        sub == fk ? "cab angle phi4 for --theta" : "cab angle phi4 for the sensor angles printed");
  }
  cli::add_numbers(*fk, "--phi", o.phi, 4, "PHI1 PHI2 PHI3 PHI4",
                   "inclinometer angles boom, stick, bucket, cab (Eq. 1's phi)");
  cli::add_numbers(*fk, "--theta", o.theta, 3, "THETA1 THETA2 THETA3", "joint angles boom, stick, bucket");
  cli::add_numbers(*ik, "--tip", o.tip, 2, "X Z", "bucket tip in S0 [m]");
  cli::add_numbers(*ik, "--stick-end", o.stick_end, 2, "X Z", "stick end (bucket pin) in S0 [m]");
  cli::add_number(*ik, "--bucket-angle", o.bucket_angle, cli::Range{}, "A", "bucket angle to the horizontal")
      ->required();
}

/// The rules between options that CLI11 cannot say on its own. Throws cli::UsageError.
void check(const CLI::App& app, Options& o) {
  const CLI::App* sub = app.get_subcommands().front();
  o.command = sub->get_name();
  o.cab_given = sub->count("--cab") > 0;
  if (o.command == "fk") {
    if (o.phi.empty() == o.theta.empty()) throw cli::UsageError("fk needs exactly one of --phi or --theta");
    if (!o.phi.empty() && o.cab_given)
      throw cli::UsageError("fk --phi takes the cab angle as its fourth value, not --cab");
  } else if (o.tip.empty() == o.stick_end.empty()) {
    throw cli::UsageError("ik needs exactly one of --tip or --stick-end");
  }
  // Finite is not enough: --phi 1e308 gave NaN joint angles reported as "within" the limits and
  // "inside" the workspace, exit 0. An angle is one turn either way at most (an inclinometer
  // reads +-180 deg), a position within 100 m of the boom foot (no excavator reaches half).
  const double turn = o.deg ? 360.0 : 2 * std::numbers::pi;
  const auto g = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  const auto angles = [&](const char* flag, const std::vector<double>& v) {
    for (const double a : v) {
      if (std::abs(a) > turn)
        throw cli::UsageError(std::string(flag) + ": angle " + g(a) + (o.deg ? " deg" : " rad") +
                              " is more than one turn (|angle| <= " + (o.deg ? "360 deg" : "2 pi rad") + ")");
    }
  };
  angles("--phi", o.phi);
  angles("--theta", o.theta);
  angles("--cab", {o.cab});
  angles("--bucket-angle", {o.bucket_angle});
  for (const auto& [flag, v] : {std::pair{"--tip", &o.tip}, std::pair{"--stick-end", &o.stick_end}}) {
    for (const double x : *v) {
      if (std::abs(x) > 100.0)
        throw cli::UsageError(std::string(flag) + ": " + g(x) + " m is more than 100 m from the boom foot");
    }
  }
}

/// Human-readable list of joint-limit violations, empty when within limits.
std::string limit_violations(const MachineConfig& m, const JointVector& theta, bool deg) {
  const double k = deg ? 1.0 / kRadPerDeg : 1.0;
  const char* unit = deg ? " deg" : " rad";
  const int dec = deg ? 4 : 6;
  std::string s;
  for (Eigen::Index j = 0; j < 3; ++j) {
    const double lo = m.limits.joints.lower[j];
    const double hi = m.limits.joints.upper[j];
    const std::string name = std::string(kJoints[static_cast<std::size_t>(j)]) + " theta_" +
                             std::to_string(j + 1) + " = " + num(theta[j] * k, dec) + unit;
    if (theta[j] < lo) s += (s.empty() ? "" : "; ") + name + " below its min " + num(lo * k, dec) + unit;
    if (theta[j] > hi) s += (s.empty() ? "" : "; ") + name + " above its max " + num(hi * k, dec) + unit;
  }
  return s;
}

std::string workspace_violations(const MachineConfig& m, const ArmPose& pose) {
  const core::WorkspaceLimits& w = m.limits.workspace;
  const Eigen::Vector2d& t = pose.bucket_tip_m;
  std::string s;
  auto add = [&](const std::string& what) { s += (s.empty() ? "" : "; ") + what; };
  if (t.y() < w.z_min_m)
    add("tip z " + num(t.y(), 4) + " m below the depth floor " + num(w.z_min_m, 4) + " m");
  if (t.y() > w.z_max_m) add("tip z " + num(t.y(), 4) + " m above the ceiling " + num(w.z_max_m, 4) + " m");
  if (t.x() < w.x_min_m)
    add("tip x " + num(t.x(), 4) + " m nearer than the wall at " + num(w.x_min_m, 4) + " m");
  if (t.x() > w.x_max_m) add("tip x " + num(t.x(), 4) + " m beyond the wall at " + num(w.x_max_m, 4) + " m");
  return s;
}

void report(const Options& o, const MachineConfig& m, const JointVector& theta, const SensorAngles& phi,
            std::ostream& out) {
  const ArmPose pose = core::forward_kinematics(m.arm, theta);
  const std::string limits = limit_violations(m, theta, o.deg);
  const std::string workspace = workspace_violations(m, pose);
  const double singular = core::singularity_measure(theta);
  // What each inclinometer itself would show on its configured axis: phi_i = sign * reading.
  SensorAngles reading;
  for (int i = 0; i < 4; ++i) reading[i] = m.sensors.sensor[static_cast<std::size_t>(i)].sign * phi[i];

  if (o.json) {
    // Key order as documented (ordered_json); doubles print as the shortest text that reads
    // back as the same value, so the JSON keeps full precision.
    nlohmann::ordered_json j;
    j["command"] = o.command;
    j["machine"] = m.name;
    j["machine_file"] = o.machine;
    j["phi_rad"] = values(phi);
    j["sensor_reading_rad"] = values(reading);
    j["theta_rad"] = values(theta);
    j["stick_end_m"] = values(pose.stick_end_m);
    j["bucket_tip_m"] = values(pose.bucket_tip_m);
    j["bucket_angle_rad"] = pose.bucket_angle_rad;
    j["within_joint_limits"] = limits.empty();
    j["within_workspace"] = workspace.empty();
    j["singularity_measure"] = singular;
    out << j.dump() << "\n";
    return;
  }
  const double k = o.deg ? 1.0 / kRadPerDeg : 1.0;
  const int dec = o.deg ? 4 : 6;
  const std::string unit = o.deg ? "[deg]" : "[rad]";
  out << "machine       " << m.name << " (" << o.machine << ")\n";
  out << "phi           ";
  for (int i = 0; i < 4; ++i)
    out << kSensors[static_cast<std::size_t>(i)] << " " << num(phi[i] * k, dec) << "  ";
  out << unit << (o.command == "fk" && !o.phi.empty() ? "" : "  (cab at the given phi4)") << "\n";
  out << "sensor axis   ";
  for (int i = 0; i < 4; ++i) {
    const core::SensorMapping& s = m.sensors.sensor[static_cast<std::size_t>(i)];
    out << kSensors[static_cast<std::size_t>(i)] << " " << core::to_string(s.axis) << " "
        << num(reading[i] * k, dec) << "  ";
  }
  out << unit << "  (reading = sign * phi)\n";
  out << "theta         ";
  for (int j = 0; j < 3; ++j)
    out << kJoints[static_cast<std::size_t>(j)] << " " << num(theta[j] * k, dec) << "  ";
  out << unit << "\n";
  out << "stick end     x " << num(pose.stick_end_m.x(), 4) << "  z " << num(pose.stick_end_m.y(), 4)
      << "  [m]\n";
  out << "bucket tip    x " << num(pose.bucket_tip_m.x(), 4) << "  z " << num(pose.bucket_tip_m.y(), 4)
      << "  [m]\n";
  out << "bucket angle  " << num(pose.bucket_angle_rad * k, dec) << "  " << unit << "  (to the horizontal)\n";
  out << "joint limits  " << (limits.empty() ? "within" : "OUTSIDE: " + limits) << "\n";
  out << "workspace     " << (workspace.empty() ? "inside" : "OUTSIDE: " + workspace) << "\n";
  out << "singularity   " << num(singular, 3)
      << "  (|sin theta_2|: 0 = stretched or folded, 1 = right angle)\n";
}

/// The IK failure explained with numbers (distance and reach, or which limit).
std::string explain_ik_failure(const MachineConfig& m, core::IkStatus status,
                               const Eigen::Vector2d& stick_end, double bucket_angle, bool deg) {
  if (status == core::IkStatus::kUnreachable) {
    const double r = stick_end.norm();
    return "the stick end (" + num(stick_end.x(), 4) + ", " + num(stick_end.y(), 4) + ") m is " + num(r, 4) +
           " m from the boom foot pin; this arm reaches only between " +
           num(std::abs(m.arm.l1_m - m.arm.l2_m), 4) + " and " + num(m.arm.l1_m + m.arm.l2_m, 4) +
           " m (ends excluded: stretched or folded arm)";
  }
  if (status == core::IkStatus::kOutsideLimits) {
    core::JointLimits none;
    none.lower.setConstant(-std::numeric_limits<double>::infinity());
    none.upper.setConstant(std::numeric_limits<double>::infinity());
    JointVector theta = JointVector::Zero();
    if (core::inverse_kinematics(m.arm, none, stick_end, bucket_angle, theta) == core::IkStatus::kOk) {
      return "the solution is outside the joint limits: " + limit_violations(m, theta, deg);
    }
  }
  return core::to_string(status);
}

int run(const Options& o, std::ostream& out) {
  const MachineConfig m = core::load_machine_config(o.machine);
  const double k = o.deg ? kRadPerDeg : 1.0;  // input angles -> rad
  if (o.command == "fk") {
    JointVector theta;
    SensorAngles phi;
    if (!o.phi.empty()) {
      for (int i = 0; i < 4; ++i) phi[i] = o.phi[static_cast<std::size_t>(i)] * k;
      theta = core::joint_angles_from_sensors(m.arm, phi);  // Eq. (1)
    } else {
      for (int j = 0; j < 3; ++j) theta[j] = o.theta[static_cast<std::size_t>(j)] * k;
      phi = core::sensors_from_joint_angles(m.arm, theta, o.cab * k);
    }
    report(o, m, theta, phi, out);
    return kExitOk;
  }
  const double bucket_angle = o.bucket_angle * k;
  const bool by_tip = !o.tip.empty();
  const std::vector<double>& target = by_tip ? o.tip : o.stick_end;
  const Eigen::Vector2d xz(target[0], target[1]);
  // The stick end the tip implies, for the error message; the IK itself repeats this.
  const Eigen::Vector2d stick_end =
      by_tip ? Eigen::Vector2d(xz - m.arm.bucket_tip_m *
                                        Eigen::Vector2d(std::cos(bucket_angle), -std::sin(bucket_angle)))
             : xz;
  JointVector theta = JointVector::Zero();
  const core::IkStatus status =
      by_tip ? core::inverse_kinematics_tip(m.arm, m.limits.joints, xz, bucket_angle, theta)
             : core::inverse_kinematics(m.arm, m.limits.joints, xz, bucket_angle, theta);
  if (status != core::IkStatus::kOk)
    throw TargetError{explain_ik_failure(m, status, stick_end, bucket_angle, o.deg)};
  report(o, m, theta, core::sensors_from_joint_angles(m.arm, theta, o.cab * k), out);
  // A pose the daemon would refuse to go to (its workspace box) is no answer to "take me there":
  // the report is printed, and the exit code says so (it said 0 with only "OUTSIDE" in the text).
  const std::string workspace = workspace_violations(m, core::forward_kinematics(m.arm, theta));
  if (!workspace.empty()) throw TargetError{"the pose is outside the machine's workspace: " + workspace};
  return kExitOk;
}

}  // namespace

std::string kinematics_usage() {
  Options o;
  CLI::App app;
  build(app, o);
  return cli::help_text(app);
}

int run_kinematics_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  Options o;
  CLI::App app;
  build(app, o);
  try {
    switch (cli::parse(app, args)) {
      case cli::Parsed::kHelp:
        out << cli::help_text(app);
        return kExitOk;
      case cli::Parsed::kVersion:
        out << cli::version_line("exc-kinematics") << "\n";
        return kExitOk;
      case cli::Parsed::kRun:
        break;
    }
    check(app, o);
    return run(o, out);
  } catch (const cli::UsageError& e) {
    err << "exc-kinematics: error: " << e.what() << "\n(see exc-kinematics --help)\n";
    return kExitUsage;
  } catch (const core::ConfigError& e) {
    err << "exc-kinematics: error: machine file refused: " << e.what() << "\n";
    return kExitUsage;
  } catch (const TargetError& e) {
    err << "exc-kinematics: error: " << e.message << "\n";
    return kExitNoSolution;
  }
}

}  // namespace exc::tools
