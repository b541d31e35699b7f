// exc-kinematics: Eq. (1) (sensor angles -> joint angles), Eq. (2) and the bucket geometry
// (joint angles -> stick end, tip, bucket angle), and the analytic inverse kinematics, over the
// parameters of one machine file.
#include "kinematics_cli.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>

#include "exc/core/arm_model.hpp"
#include "exc/core/estimator.hpp"
#include "exc/core/machine_config.hpp"

namespace exc::tools {

namespace {

using core::ArmPose;
using core::JointVector;
using core::MachineConfig;
using core::SensorAngles;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr std::array<const char*, 3> kJoints{"boom", "stick", "bucket"};
constexpr std::array<const char*, 4> kSensors{"boom", "stick", "bucket", "cab"};

/// A usage mistake: reported with a pointer to --help.
struct UsageError {
  std::string message;
};

/// A well-formed request the machine cannot satisfy (unreachable, outside limits).
struct TargetError {
  std::string message;
};

bool parse_number(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

std::string num(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

/// Shortest text that reads back as the same double (JSON keeps full precision).
std::string exact(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string json_string(std::string_view s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      q += '\\';
      q += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      q += buf;
    } else {
      q += ch;
    }
  }
  return q + "\"";
}

template <class Vec>
std::string json_array(const Vec& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + exact(v[i]);
  return s + "]";
}

struct Options {
  std::string command;  ///< fk | ik
  std::string machine;
  std::optional<std::array<double, 4>> phi;
  std::optional<std::array<double, 3>> theta;
  std::optional<std::array<double, 2>> tip;
  std::optional<std::array<double, 2>> stick_end;
  std::optional<double> bucket_angle;
  double cab = 0.0;
  bool cab_given = false;
  bool deg = false;
  bool json = false;
  bool help = false;
};

template <std::size_t N>
std::array<double, N> take_numbers(const std::vector<std::string>& args, std::size_t& i,
                                   const std::string& opt, const char* names) {
  std::array<double, N> v{};
  for (std::size_t k = 0; k < N; ++k) {
    if (i + 1 >= args.size()) {
      throw UsageError{opt + " needs " + std::to_string(N) + " numbers (" + names + "), got " +
                       std::to_string(k)};
    }
    const std::string& a = args[++i];
    if (!parse_number(a, v[k])) {
      std::string msg = opt;
      msg.append(": '").append(a).append("' is not a finite number (").append(names).append(")");
      throw UsageError{msg};
    }
  }
  return v;
}

Options parse(const std::vector<std::string>& args) {
  Options o;
  std::size_t i = 0;
  if (args.empty()) throw UsageError{"no command given (fk or ik)"};
  for (; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "fk" || a == "ik") {
      if (!o.command.empty()) throw UsageError{"two commands given ('" + o.command + "' and '" + a + "')"};
      o.command = a;
    } else if (a == "--machine") {
      if (i + 1 >= args.size()) throw UsageError{"--machine needs a file"};
      o.machine = args[++i];
    } else if (a == "--phi") {
      o.phi = take_numbers<4>(args, i, a, "boom stick bucket cab");
    } else if (a == "--theta") {
      o.theta = take_numbers<3>(args, i, a, "theta1 theta2 theta3");
    } else if (a == "--tip") {
      o.tip = take_numbers<2>(args, i, a, "x z");
    } else if (a == "--stick-end") {
      o.stick_end = take_numbers<2>(args, i, a, "x z");
    } else if (a == "--bucket-angle") {
      o.bucket_angle = take_numbers<1>(args, i, a, "angle")[0];
    } else if (a == "--cab") {
      o.cab = take_numbers<1>(args, i, a, "cab angle phi4")[0];
      o.cab_given = true;
    } else if (a == "--deg") {
      o.deg = true;
    } else if (a == "--json") {
      o.json = true;
    } else {
      throw UsageError{"unknown argument '" + a + "'"};
    }
  }
  if (o.help) return o;
  if (o.command.empty()) throw UsageError{"no command given (fk or ik)"};
  if (o.machine.empty()) throw UsageError{o.command + " needs --machine FILE"};
  if (o.command == "fk") {
    if (o.phi.has_value() == o.theta.has_value())
      throw UsageError{"fk needs exactly one of --phi or --theta"};
    if (o.tip || o.stick_end || o.bucket_angle)
      throw UsageError{"fk takes no --tip, --stick-end or --bucket-angle"};
    if (o.phi && o.cab_given) throw UsageError{"fk --phi takes the cab angle as its fourth value, not --cab"};
  } else {
    if (o.tip.has_value() == o.stick_end.has_value())
      throw UsageError{"ik needs exactly one of --tip or --stick-end"};
    if (!o.bucket_angle) throw UsageError{"ik needs --bucket-angle"};
    if (o.phi || o.theta) throw UsageError{"ik takes no --phi or --theta"};
  }
  return o;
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
    out << "{\"command\": " << json_string(o.command) << ", \"machine\": " << json_string(m.name)
        << ", \"machine_file\": " << json_string(o.machine) << ", \"phi_rad\": " << json_array(phi)
        << ", \"sensor_reading_rad\": " << json_array(reading) << ", \"theta_rad\": " << json_array(theta)
        << ", \"stick_end_m\": " << json_array(pose.stick_end_m)
        << ", \"bucket_tip_m\": " << json_array(pose.bucket_tip_m)
        << ", \"bucket_angle_rad\": " << exact(pose.bucket_angle_rad)
        << ", \"within_joint_limits\": " << (limits.empty() ? "true" : "false")
        << ", \"within_workspace\": " << (workspace.empty() ? "true" : "false")
        << ", \"singularity_measure\": " << exact(singular) << "}\n";
    return;
  }
  const double k = o.deg ? 1.0 / kRadPerDeg : 1.0;
  const int dec = o.deg ? 4 : 6;
  const std::string unit = o.deg ? "[deg]" : "[rad]";
  out << "machine       " << m.name << " (" << o.machine << ")\n";
  out << "phi           ";
  for (int i = 0; i < 4; ++i)
    out << kSensors[static_cast<std::size_t>(i)] << " " << num(phi[i] * k, dec) << "  ";
  out << unit << (o.command == "fk" && o.phi ? "" : "  (cab at the given phi4)") << "\n";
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
    if (o.phi) {
      for (int i = 0; i < 4; ++i) phi[i] = (*o.phi)[static_cast<std::size_t>(i)] * k;
      theta = core::joint_angles_from_sensors(m.arm, phi);  // Eq. (1)
    } else {
      for (int j = 0; j < 3; ++j) theta[j] = (*o.theta)[static_cast<std::size_t>(j)] * k;
      phi = core::sensors_from_joint_angles(m.arm, theta, o.cab * k);
    }
    report(o, m, theta, phi, out);
    return kExitOk;
  }
  const double bucket_angle = *o.bucket_angle * k;
  const auto& target = o.tip ? *o.tip : *o.stick_end;
  const Eigen::Vector2d xz(target[0], target[1]);
  // The stick end the tip implies, for the error message; the IK itself repeats this.
  const Eigen::Vector2d stick_end =
      o.tip ? Eigen::Vector2d(xz - m.arm.bucket_tip_m *
                                       Eigen::Vector2d(std::cos(bucket_angle), -std::sin(bucket_angle)))
            : xz;
  JointVector theta = JointVector::Zero();
  const core::IkStatus status =
      o.tip ? core::inverse_kinematics_tip(m.arm, m.limits.joints, xz, bucket_angle, theta)
            : core::inverse_kinematics(m.arm, m.limits.joints, xz, bucket_angle, theta);
  if (status != core::IkStatus::kOk)
    throw TargetError{explain_ik_failure(m, status, stick_end, bucket_angle, o.deg)};
  report(o, m, theta, core::sensors_from_joint_angles(m.arm, theta, o.cab * k), out);
  return kExitOk;
}

}  // namespace

std::string kinematics_usage() {
  return R"(exc-kinematics: where is the bucket for these sensor readings, and the reverse.

Usage:
  exc-kinematics fk --machine FILE --phi PHI1 PHI2 PHI3 PHI4 [--deg] [--json]
  exc-kinematics fk --machine FILE --theta THETA1 THETA2 THETA3 [--cab PHI4] [--deg] [--json]
  exc-kinematics ik --machine FILE (--tip X Z | --stick-end X Z) --bucket-angle A [--cab PHI4]
                    [--deg] [--json]
  exc-kinematics --help

fk   --phi: inclinometer angles boom, stick, bucket, cab, already in the arm plane and sign of
     Eq. (1) (phi_i = sign * reading of the configured axis) -> joint angles (Eq. 1), stick end
     (Eq. 2), bucket tip and bucket angle. --theta: joint angles -> the same, plus the phi the
     sensors would read with the cab at --cab (default 0: level).
ik   bucket tip (or stick end) x z in S0 and bucket angle to the horizontal -> joint angles (the
     branch the machine reaches, joint limits checked) and the phi the sensors would read.

Units: metres; angles in radians, or degrees with --deg (inputs and printed angles). Frame S0:
origin at the boom foot pin, x forward, z up (docs/FRAMES.md). --json prints one JSON object in
SI units (m, rad) whatever --deg says.

Exit status: 0 success; 2 bad arguments, unreadable or invalid machine file, unreachable target,
or a solution outside the joint limits.
)";
}

int run_kinematics_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    const Options o = parse(args);
    if (o.help) {
      out << kinematics_usage();
      return kExitOk;
    }
    return run(o, out);
  } catch (const UsageError& e) {
    err << "exc-kinematics: error: " << e.message << "\n(see exc-kinematics --help)\n";
  } catch (const TargetError& e) {
    err << "exc-kinematics: error: " << e.message << "\n";
  } catch (const core::ConfigError& e) {
    err << "exc-kinematics: error: machine file refused: " << e.what() << "\n";
  }
  return kExitError;
}

}  // namespace exc::tools
