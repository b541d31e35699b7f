// Machine configuration: one schema (describe() below) drives reading, writing, in-memory
// validation and comparison, so a field cannot be loaded but forgotten when saving, or compared
// but never validated.
#include "exc/core/machine_config.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>
#include <variant>
#include <vector>

namespace exc::core {

namespace {

// ---- numbers -------------------------------------------------------------------------------

// Degrees are converted in long double: x87 extended (amd64) or quad (arm64) precision makes
// deg -> rad -> deg -> rad land on the same double for every radian value, which a plain double
// multiply cannot (about one value in ten would move by an ulp).
constexpr long double kPiL = 3.141592653589793238462643383279502884L;
double deg_to_rad(long double deg) {
  return static_cast<double>(deg * kPiL / 180.0L);
}
long double rad_to_deg(double rad) {
  return static_cast<long double>(rad) * 180.0L / kPiL;
}

std::string format_real(double x) {
  char buf[64];
  // Shortest decimal that parses back to the same double.
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// Parses a YAML number: optional sign, decimal/exponent forms, and YAML's .inf / .nan spellings
// (so that they can be refused by name instead of as "not a number").
template <class T>
bool parse_float(std::string_view s, T& out) {
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    out = negative ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::infinity();
    return true;
  }
  if (s == ".nan" || s == ".NaN" || s == ".NAN") {
    out = std::numeric_limits<T>::quiet_NaN();
    return true;
  }
  if (body.empty() || !(std::isdigit(static_cast<unsigned char>(body.front())) || body.front() == '.')) {
    return false;
  }
  T v{};
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v, std::chars_format::general);
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return false;
  out = negative ? -v : v;
  return true;
}

bool parse_integer(std::string_view s, long long& out) {
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  int base = 10;
  if (body.size() > 2 && body[0] == '0' && (body[1] == 'x' || body[1] == 'X')) {
    base = 16;
    body.remove_prefix(2);
  }
  if (body.empty()) return false;
  long long v = 0;
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v, base);
  if (r.ec != std::errc() || r.ptr != body.data() + body.size()) return false;
  out = negative ? -v : v;
  return true;
}

// The shortest degree text whose conversion gives back exactly `rad`.
std::string format_degrees(double rad) {
  const long double deg = rad_to_deg(rad);
  char buf[64];
  for (int digits = 1; digits <= 24; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*Lg", digits, deg);
    long double back = 0;
    if (parse_float(buf, back) && deg_to_rad(back) == rad) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.24Lg", deg);
  return buf;
}

std::string format_hex(unsigned v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%02X", v);
  return buf;
}

std::string quote(std::string_view s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      case '\r':
        q += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7F) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02X", static_cast<unsigned>(c));
          q += buf;
        } else {
          q += ch;
        }
    }
  }
  return q + "\"";
}

// ---- rules -----------------------------------------------------------------------------------

constexpr double kInf = std::numeric_limits<double>::infinity();

/// An interval in the file's units; open ends exclude the bound, infinite ends are unbounded.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
  const char* unit = "";
};

Range open_closed(double lo, double hi, const char* unit) {
  return {lo, hi, true, false, unit};
}
Range closed(double lo, double hi, const char* unit) {
  return {lo, hi, false, false, unit};
}
Range closed_open(double lo, double hi, const char* unit) {
  return {lo, hi, false, true, unit};
}
Range open(double lo, double hi, const char* unit) {
  return {lo, hi, true, true, unit};
}

template <class T>
bool in_range(T v, T lo, T hi, const Range& r) {
  if (r.lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (r.hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string range_rule(const Range& r, const std::string& got) {
  std::string s;
  const std::string unit = *r.unit ? std::string(" ") + r.unit : "";
  if (std::isinf(r.lo)) {
    s = std::string("must be ") + (r.hi_open ? "< " : "<= ") + format_real(r.hi) + unit;
  } else if (std::isinf(r.hi)) {
    s = std::string("must be ") + (r.lo_open ? "> " : ">= ") + format_real(r.lo) + unit;
  } else {
    s = std::string("must be in ") + (r.lo_open ? "(" : "[") + format_real(r.lo) + ", " + format_real(r.hi) +
        (r.hi_open ? ")" : "]") + unit;
  }
  return s + " (got " + got + ")";
}

enum class TextRule : std::uint8_t { kAny, kNonEmpty, kDate };

const char* text_rule_violation(const std::string& s, TextRule rule) {
  if (rule == TextRule::kNonEmpty && s.empty()) return "must not be empty";
  if (rule == TextRule::kDate) {
    auto digits = [&](std::size_t from, std::size_t n) {
      for (std::size_t i = from; i < from + n; ++i) {
        if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
      }
      return true;
    };
    const bool shape = s.size() >= 10 && digits(0, 4) && s[4] == '-' && digits(5, 2) && s[7] == '-' &&
                       digits(8, 2) && (s.size() == 10 || s[10] == 'T' || s[10] == ' ');
    if (!shape) return "must be an ISO 8601 date, YYYY-MM-DD[Thh:mm:ss...]";
    const int month = (s[5] - '0') * 10 + (s[6] - '0');
    const int day = (s[8] - '0') * 10 + (s[9] - '0');
    if (month < 1 || month > 12 || day < 1 || day > 31)
      return "must be an ISO 8601 date with a valid month and day";
  }
  return nullptr;
}

template <class E>
struct Choice {
  const char* name;
  E value;
};
constexpr std::array<Choice<SlopePgn>, 2> kPgnChoices{{{"ssi2", SlopePgn::kSsi2}, {"ssi", SlopePgn::kSsi}}};
constexpr std::array<Choice<SlopeAxis>, 2> kAxisChoices{
    {{"pitch", SlopeAxis::kPitch}, {"roll", SlopeAxis::kRoll}}};

constexpr std::array<Choice<AntiWindup>, 3> kAntiWindupChoices{
    {{"none", AntiWindup::kNone},
     {"conditional_integration", AntiWindup::kConditionalIntegration},
     {"back_calculation", AntiWindup::kBackCalculation}}};

constexpr std::array<const char*, 3> kJointNames{"boom", "stick", "bucket"};
constexpr std::array<const char*, 4> kSensorNames{"boom", "stick", "bucket", "cab"};

// ---- the schema ------------------------------------------------------------------------------
//
// describe() lists every field once, with its key, unit, allowed range and comment. A visitor V
// provides: section(key, doc, fn), real(key, double&, Range, doc), angle(key, double& rad,
// Range-in-degrees, doc), integer(key, int&, lo, hi, doc), address(key, uint8_t&, doc),
// sign(key, int&, doc), text(key, string&, TextRule, doc), choice(key, E&, choices, doc),
// poly(key, Polynomial&, doc).

template <class V>
void describe_pid(V& v, PidGains& p, double max_output, const char* out_unit) {
  v.real("kp", p.kp, closed(0, 1e4, ""), "proportional gain");
  v.real("ki", p.ki, closed(0, 1e4, ""), "integral gain");
  v.real("kd", p.kd, closed(0, 1e4, ""), "derivative gain");
  v.real("output_min", p.output_min, closed(-max_output, max_output, out_unit), "lower output clamp");
  v.real("output_max", p.output_max, closed(-max_output, max_output, out_unit), "upper output clamp");
  v.choice("anti_windup", p.anti_windup, kAntiWindupChoices,
           "none | conditional_integration | back_calculation");
  v.real("tracking_gain_per_s", p.tracking_gain, closed(0, 1e4, "1/s"), "back-calculation kb, 0 = ki/kp");
}

template <class V>
void describe(V& v, MachineConfig& c, int& schema_version) {
  v.integer("schema_version", schema_version, MachineConfig::kSchemaVersion, MachineConfig::kSchemaVersion,
            "format of this file");
  v.text("name", c.name, TextRule::kNonEmpty, "short machine id");
  v.text("description", c.description, TextRule::kAny, "free text");
  v.section("provenance", "where these numbers came from", [&] {
    v.text("date", c.provenance.date, TextRule::kDate, "ISO 8601 date of the file");
    v.text("source", c.provenance.source, TextRule::kNonEmpty,
           "nominal | exc-calibrate-arm | exc-fit-joints | ...");
    v.text("input_digest", c.provenance.input_digest, TextRule::kAny, "digest of the calibration input data");
    v.real("residual_rms_m", c.provenance.residual_rms_m, closed(0, 100, "m"),
           "RMS residual of the fit, 0 = none");
  });
  v.section("arm", "simplified arm model, Eq. (1)-(2)", [&] {
    v.real("l1_m", c.arm.l1_m, open_closed(0, 50, "m"), "boom link, foot pin -> boom/stick pin");
    v.real("l2_m", c.arm.l2_m, open_closed(0, 50, "m"), "stick link, boom/stick pin -> stick/bucket pin");
    v.angle("alpha1_deg", c.arm.alpha1_rad, closed(-180, 180, "deg"), "boom sensor mounting angle");
    v.angle("alpha2_deg", c.arm.alpha2_rad, closed(-180, 180, "deg"), "stick sensor mounting angle");
    v.angle("alpha3_deg", c.arm.alpha3_rad, closed(-180, 180, "deg"), "bucket sensor mounting angle");
    v.real("bucket_tip_m", c.arm.bucket_tip_m, open_closed(0, 20, "m"), "stick/bucket pin -> bucket tip");
    v.angle("bucket_bottom_deg", c.arm.bucket_bottom_rad, closed(-180, 180, "deg"),
            "pin->tip line -> bucket floor angle");
  });
  v.section("sensors", "inclinometers: phi_i = sign * reading(axis)", [&] {
    for (std::size_t i = 0; i < kSensorNames.size(); ++i) {
      SensorMapping& s = c.sensors.sensor[i];
      v.section(kSensorNames[i], nullptr, [&] {
        v.address("source_address", s.source_address, "J1939 source address, 0..253");
        v.choice("pgn", s.pgn, kPgnChoices, "ssi2 (PGN 61481) | ssi (PGN 61459)");
        v.choice("axis", s.axis, kAxisChoices, "pitch | roll: the axis in the arm plane");
        v.sign("sign", s.sign, "+1 | -1");
        v.real("period_s", s.period_s, open_closed(0, 1, "s"), "transmit period");
      });
    }
  });
  v.section("limits", "soft limits, enforced in every mode", [&] {
    v.section("joints", "theta convention of exc/core/arm_model.hpp", [&] {
      // Per-joint plausibility: the boom cannot point below straight down or above straight up,
      // theta_2 must stay in (0, 180) deg for the IK branch, the bucket may swing a full turn.
      const std::array<Range, 3> ranges{closed(-90, 90, "deg"), open(0, 180, "deg"),
                                        closed(-180, 180, "deg")};
      for (std::size_t j = 0; j < 3; ++j) {
        const auto i = static_cast<Eigen::Index>(j);
        v.section(kJointNames[j], nullptr, [&] {
          v.angle("min_deg", c.limits.joints.lower(i), ranges[j], "lower soft limit");
          v.angle("max_deg", c.limits.joints.upper(i), ranges[j], "upper soft limit");
          v.real("max_speed_rad_s", c.limits.max_speed_rad_s(i), open_closed(0, 10, "rad/s"), "max |omega|");
        });
      }
    });
    v.section("workspace", "bucket tip box in S0", [&] {
      v.real("z_min_m", c.limits.workspace.z_min_m, closed(-100, 100, "m"), "depth floor");
      v.real("z_max_m", c.limits.workspace.z_max_m, closed(-100, 100, "m"), "ceiling");
      v.real("x_min_m", c.limits.workspace.x_min_m, closed(-100, 100, "m"), "near virtual wall");
      v.real("x_max_m", c.limits.workspace.x_max_m, closed(-100, 100, "m"), "far virtual wall");
    });
  });
  v.section("joint_model", "Eq. (9): omega = omega_m(theta) * v_n(|p|); duty p as a fraction", [&] {
    for (std::size_t j = 0; j < 3; ++j) {
      JointModel& m = c.joint_model[j];
      v.section(kJointNames[j], nullptr, [&] {
        v.real("p_ref", m.p_ref, open_closed(0, 1, ""), "reference duty of the omega_m fit");
        v.angle("theta_min_deg", m.theta_min_rad, closed(-360, 360, "deg"), "fit valid from");
        v.angle("theta_max_deg", m.theta_max_rad, closed(-360, 360, "deg"), "fit valid to");
        for (int dir = 0; dir < 2; ++dir) {
          JointDirectionModel& d = dir == 0 ? m.positive : m.negative;
          v.section(dir == 0 ? "positive" : "negative", dir == 0 ? "duty > 0, theta increasing" : "duty < 0",
                    [&] {
                      v.poly("omega_m_rad_s", d.omega_m, "omega_m(theta [rad]) [rad/s], ascending powers");
                      v.poly("v_n", d.v_n, "v_n(|p|), ascending powers, v_n(p_ref) = 1");
                      v.real("deadzone", d.deadzone, closed_open(0, 1, ""), "|duty| where motion starts");
                    });
        }
      });
    }
  });
  v.section("gains", "controller gains", [&] {
    v.section("velocity", "Eq. (11)-(12): error [rad/s] -> duty [fraction]", [&] {
      for (std::size_t j = 0; j < 3; ++j) {
        v.section(kJointNames[j], nullptr, [&] { describe_pid(v, c.gains.velocity[j], 1.0, "duty"); });
      }
    });
    v.section("trajectory", "Eq. (13): position error [rad] -> velocity [rad/s]", [&] {
      for (std::size_t j = 0; j < 3; ++j) {
        v.section(kJointNames[j], nullptr, [&] { describe_pid(v, c.gains.trajectory[j], 10.0, "rad/s"); });
      }
    });
    v.section("bucket_lock", "Eq. (15): bucket angle error [rad] -> bucket velocity [rad/s]",
              [&] { describe_pid(v, c.gains.bucket_lock, 10.0, "rad/s"); });
  });
  v.section("safety", "supervisor thresholds", [&] {
    v.real("sensor_stale_periods", c.safety.sensor_stale_periods, closed(1, 100, "periods"),
           "stale after this many sensor periods without a frame");
    v.real("max_sensor_rate_rad_s", c.safety.max_sensor_rate_rad_s, open_closed(0, 50, "rad/s"),
           "implausible sensor rate");
    v.angle("max_jump_deg", c.safety.max_jump_rad, open_closed(0, 180, "deg"),
            "implausible step between frames");
    v.real("frozen_time_s", c.safety.frozen_time_s, open_closed(0, 600, "s"),
           "unchanged while moving -> frozen");
    v.real("teleop_timeout_s", c.safety.teleop_timeout_s, open_closed(0, 10, "s"),
           "teleop command too old -> stop");
    v.integer("consecutive_overruns_fault", c.safety.consecutive_overruns_fault, 1, 1000,
              "missed cycles in a row -> fault");
  });
  v.section("plc", "PLC link (PGN 0xFF10 command, 0xFF11 status)", [&] {
    v.address("source_address", c.plc.source_address, "the PLC's J1939 source address");
    v.address("daemon_address", c.plc.daemon_address, "our source address on command frames");
    v.real("command_period_s", c.plc.command_period_s, open_closed(0, 0.025, "s"),
           "command frame period = control period (well inside the PLC's 50 ms watchdog)");
    v.real("status_timeout_s", c.plc.status_timeout_s, open_closed(0, 10, "s"),
           "no status this long -> fault");
  });
}

// ---- positions -------------------------------------------------------------------------------

struct Pos {
  int line = 0;  ///< 1-based; 0 = no position
  int column = 0;
};

Pos pos_of(const YAML::Mark& m) {
  if (m.is_null() || m.line < 0 || m.column < 0) return {};
  return {m.line + 1, m.column + 1};
}

Pos pos_of(const YAML::Node& n) {
  return n.IsDefined() ? pos_of(n.Mark()) : Pos{};
}

/// Raises the errors of one source (a file, or an in-memory struct) and knows where keys were.
class Reporter {
 public:
  explicit Reporter(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(Pos p, const std::string& path, const std::string& rule) const {
    throw ConfigError(file_, p.line, p.column, path, rule);
  }
  [[noreturn]] void fail(const std::string& path, const std::string& rule) const {
    fail(where(path), path, rule);
  }
  void record(const std::string& path, Pos p) { positions_[path] = p; }
  [[nodiscard]] Pos where(const std::string& path) const {
    const auto it = positions_.find(path);
    return it == positions_.end() ? Pos{} : it->second;
  }
  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::map<std::string, Pos> positions_;
};

std::string join(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string describe_node(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar: {
      std::string s = n.Scalar();
      if (s.size() > 40) s = s.substr(0, 40) + "...";
      return (n.Tag() == "!" ? "the quoted string " : "") + quote(s);
    }
    default:
      return "an undefined value";
  }
}

// ---- reading ---------------------------------------------------------------------------------

class Reader {
 public:
  Reader(Reporter& rep, const YAML::Node& root) : rep_(rep) { push("", root); }

  template <class F>
  void section(const char* key, const char* /*doc*/, F&& body) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    if (!n.IsMap()) rep_.fail(pos_of(n), path, "expected a mapping, got " + describe_node(n));
    push(path, n);
    body();
    pop();
  }

  void real(const char* key, double& x, const Range& r, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    double v = 0;
    number(n, path, v);
    if (!in_range(v, r.lo, r.hi, r)) rep_.fail(pos_of(n), path, range_rule(r, n.Scalar()));
    x = v;
  }

  void angle(const char* key, double& rad, const Range& r, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    long double deg = 0;
    number(n, path, deg);
    if (!in_range<long double>(deg, r.lo, r.hi, r)) rep_.fail(pos_of(n), path, range_rule(r, n.Scalar()));
    rad = deg_to_rad(deg);
  }

  void integer(const char* key, int& x, int lo, int hi, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    const long long v = whole_number(n, path);
    if (v < lo || v > hi) {
      rep_.fail(pos_of(n), path, range_rule(closed(lo, hi, ""), n.Scalar()));
    }
    x = static_cast<int>(v);
  }

  void address(const char* key, std::uint8_t& x, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    const long long v = whole_number(n, path);
    // 254 is J1939's null address and 255 the global address: neither names one device.
    if (v < 0 || v > 253)
      rep_.fail(pos_of(n), path, "must be a J1939 source address in [0, 253] (got " + n.Scalar() + ")");
    x = static_cast<std::uint8_t>(v);
  }

  void sign(const char* key, int& x, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    const long long v = whole_number(n, path);
    if (v != 1 && v != -1) rep_.fail(pos_of(n), path, "must be +1 or -1 (got " + n.Scalar() + ")");
    x = static_cast<int>(v);
  }

  void text(const char* key, std::string& x, TextRule rule, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    if (!n.IsScalar()) rep_.fail(pos_of(n), path, "expected a string, got " + describe_node(n));
    if (const char* broken = text_rule_violation(n.Scalar(), rule)) rep_.fail(pos_of(n), path, broken);
    x = n.Scalar();
  }

  template <class E, std::size_t N>
  void choice(const char* key, E& x, const std::array<Choice<E>, N>& choices, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    std::string names;
    for (const auto& c : choices) {
      if (n.IsScalar() && n.Scalar() == c.name) {
        x = c.value;
        return;
      }
      names += names.empty() ? c.name : std::string(", ") + c.name;
    }
    rep_.fail(pos_of(n), path, "must be one of: " + names + " (got " + describe_node(n) + ")");
  }

  void poly(const char* key, Polynomial& p, const char* /*doc*/) {
    const std::string path = join(top().path, key);
    const YAML::Node n = take(key);
    if (!n.IsSequence())
      rep_.fail(pos_of(n), path, "expected a list of coefficients, got " + describe_node(n));
    constexpr std::size_t kMax = Polynomial::kMaxDegree + 1;
    if (n.size() < 1 || n.size() > kMax) {
      rep_.fail(
          pos_of(n), path,
          "must list 1 to " + std::to_string(kMax) + " coefficients (got " + std::to_string(n.size()) + ")");
    }
    Polynomial out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const YAML::Node e = n[i];
      number(e, path + "[" + std::to_string(i) + "]", out.c[i]);
    }
    out.degree = static_cast<int>(n.size()) - 1;
    p = out;
  }

  /// Refuses the keys nobody asked for at the root (sections check their own when they close).
  void finish() { pop(); }

 private:
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
    bool used = false;
  };
  struct Frame {
    std::string path;
    YAML::Node node;
    std::vector<Entry> entries;
    std::vector<std::string> expected;
  };

  Frame& top() { return frames_.back(); }

  void push(const std::string& path, const YAML::Node& map) {
    Frame f{path, map, {}, {}};
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node k = it->first;
      if (!k.IsScalar())
        rep_.fail(pos_of(k), join(path, "?"), "a key must be a plain string, got " + describe_node(k));
      for (const Entry& e : f.entries) {
        if (e.key == k.Scalar()) {
          const Pos first = pos_of(e.key_node);
          rep_.fail(pos_of(k), join(path, k.Scalar()),
                    "duplicate key (first at line " + std::to_string(first.line) + ")");
        }
      }
      f.entries.push_back({k.Scalar(), k, it->second, false});
    }
    rep_.record(path, pos_of(map));
    frames_.push_back(std::move(f));
  }

  void pop() {
    const Frame& f = top();
    for (const Entry& e : f.entries) {
      if (e.used) continue;
      std::string expected;
      for (const std::string& k : f.expected) expected += (expected.empty() ? "" : ", ") + k;
      rep_.fail(pos_of(e.key_node), join(f.path, e.key), "unknown key (expected one of: " + expected + ")");
    }
    frames_.pop_back();
  }

  YAML::Node take(const char* key) {
    Frame& f = top();
    f.expected.emplace_back(key);
    for (Entry& e : f.entries) {
      if (e.key == key) {
        e.used = true;
        rep_.record(join(f.path, key), pos_of(e.value));
        return e.value;
      }
    }
    rep_.fail(pos_of(f.node), join(f.path, key), "required key missing");
  }

  template <class T>
  void number(const YAML::Node& n, const std::string& path, T& out) {
    if (!n.IsScalar() || n.Tag() == "!")
      rep_.fail(pos_of(n), path, "expected a number, got " + describe_node(n));
    T v{};
    if (!parse_float(n.Scalar(), v)) rep_.fail(pos_of(n), path, "expected a number, got " + describe_node(n));
    if (!std::isfinite(v)) rep_.fail(pos_of(n), path, "must be a finite number (got " + n.Scalar() + ")");
    out = v;
  }

  long long whole_number(const YAML::Node& n, const std::string& path) {
    long long v = 0;
    if (!n.IsScalar() || n.Tag() == "!" || !parse_integer(n.Scalar(), v)) {
      rep_.fail(pos_of(n), path, "expected an integer, got " + describe_node(n));
    }
    return v;
  }

  Reporter& rep_;
  std::vector<Frame> frames_;
};

// ---- checking an in-memory struct with the same per-field rules --------------------------------

class Checker {
 public:
  explicit Checker(Reporter& rep) : rep_(rep) {}

  template <class F>
  void section(const char* key, const char* /*doc*/, F&& body) {
    path_.push_back(key);
    body();
    path_.pop_back();
  }
  void real(const char* key, const double& x, const Range& r, const char*) {
    if (!std::isfinite(x)) rep_.fail(at(key), "must be a finite number (got " + format_real(x) + ")");
    if (!in_range(x, r.lo, r.hi, r)) rep_.fail(at(key), range_rule(r, format_real(x)));
  }
  void angle(const char* key, const double& rad, const Range& r, const char*) {
    if (!std::isfinite(rad)) rep_.fail(at(key), "must be a finite number (got " + format_real(rad) + ")");
    // Bounds converted like file values are, so a struct loaded from a valid file stays valid.
    if (!in_range(rad, deg_to_rad(r.lo), deg_to_rad(r.hi), r))
      rep_.fail(at(key), range_rule(r, format_degrees(rad)));
  }
  void integer(const char* key, const int& x, int lo, int hi, const char*) {
    if (x < lo || x > hi) rep_.fail(at(key), range_rule(closed(lo, hi, ""), std::to_string(x)));
  }
  void address(const char* key, const std::uint8_t& x, const char*) {
    if (x > 253)
      rep_.fail(at(key), "must be a J1939 source address in [0, 253] (got " + std::to_string(x) + ")");
  }
  void sign(const char* key, const int& x, const char*) {
    if (x != 1 && x != -1) rep_.fail(at(key), "must be +1 or -1 (got " + std::to_string(x) + ")");
  }
  void text(const char* key, const std::string& x, TextRule rule, const char*) {
    if (const char* broken = text_rule_violation(x, rule)) rep_.fail(at(key), broken);
  }
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>& choices, const char*) {
    for (const auto& c : choices) {
      if (c.value == x) return;
    }
    rep_.fail(at(key), "not one of the allowed values (" + std::to_string(static_cast<int>(x)) + ")");
  }
  void poly(const char* key, const Polynomial& p, const char*) {
    if (p.degree < 0 || p.degree > Polynomial::kMaxDegree) {
      rep_.fail(at(key), "degree must be in [0, " + std::to_string(Polynomial::kMaxDegree) + "] (got " +
                             std::to_string(p.degree) + ")");
    }
    for (int i = 0; i <= p.degree; ++i) {
      if (!std::isfinite(p.c[static_cast<std::size_t>(i)])) {
        rep_.fail(at(key) + "[" + std::to_string(i) + "]", "must be a finite number");
      }
    }
  }

 private:
  std::string at(const char* key) const {
    std::string p;
    for (const char* k : path_) p = join(p, k);
    return join(p, key);
  }
  Reporter& rep_;
  std::vector<const char*> path_;
};

// ---- rules across fields -----------------------------------------------------------------------

std::string deg_text(double rad) {
  return format_real(std::round(static_cast<double>(rad_to_deg(rad)) * 1e6) / 1e6);
}

void check_relations(const MachineConfig& c, const Reporter& rep) {
  for (std::size_t j = 0; j < 3; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const std::string base = std::string("limits.joints.") + kJointNames[j];
    if (!(c.limits.joints.upper(i) > c.limits.joints.lower(i))) {
      rep.fail(base + ".max_deg",
               "must be greater than min_deg (" + deg_text(c.limits.joints.lower(i)) + " deg)");
    }
  }
  const WorkspaceLimits& w = c.limits.workspace;
  if (!(w.z_max_m > w.z_min_m))
    rep.fail("limits.workspace.z_max_m", "must be greater than z_min_m (" + format_real(w.z_min_m) + " m)");
  if (!(w.x_max_m > w.x_min_m))
    rep.fail("limits.workspace.x_max_m", "must be greater than x_min_m (" + format_real(w.x_min_m) + " m)");

  // Every device on the bus needs its own source address, or frames would be attributed to the
  // wrong sensor (a silent, dangerous mix-up).
  std::vector<std::pair<std::string, unsigned>> addresses;
  for (std::size_t i = 0; i < kSensorNames.size(); ++i) {
    addresses.emplace_back(std::string("sensors.") + kSensorNames[i] + ".source_address",
                           c.sensors.sensor[i].source_address);
  }
  addresses.emplace_back("plc.source_address", c.plc.source_address);
  addresses.emplace_back("plc.daemon_address", c.plc.daemon_address);
  for (std::size_t a = 0; a < addresses.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (addresses[a].second == addresses[b].second) {
        rep.fail(addresses[a].first,
                 "address " + format_hex(addresses[a].second) + " is already used by " + addresses[b].first);
      }
    }
  }

  auto check_pid = [&](const PidGains& g, const std::string& base) {
    if (!(g.output_max > g.output_min)) {
      rep.fail(base + ".output_max", "must be greater than output_min (" + format_real(g.output_min) + ")");
    }
    if (const char* broken = validate(g)) rep.fail(base, broken);
  };
  for (std::size_t j = 0; j < 3; ++j) {
    check_pid(c.gains.velocity[j], std::string("gains.velocity.") + kJointNames[j]);
    check_pid(c.gains.trajectory[j], std::string("gains.trajectory.") + kJointNames[j]);
  }
  check_pid(c.gains.bucket_lock, "gains.bucket_lock");

  for (std::size_t j = 0; j < 3; ++j) {
    const JointModel& m = c.joint_model[j];
    const std::string base = std::string("joint_model.") + kJointNames[j];
    if (!(m.theta_max_rad > m.theta_min_rad)) {
      rep.fail(base + ".theta_max_deg",
               "must be greater than theta_min_deg (" + deg_text(m.theta_min_rad) + " deg)");
    }
    for (int dir = 0; dir < 2; ++dir) {
      const JointDirectionModel& d = dir == 0 ? m.positive : m.negative;
      const std::string dbase = base + (dir == 0 ? ".positive" : ".negative");
      if (!(d.deadzone < m.p_ref)) {
        rep.fail(dbase + ".deadzone", "must be below p_ref (" + format_real(m.p_ref) + ")");
      }
      // Eq. (9) normalises v_n to 1 at the reference duty; the feedforward inverts v_n, so it
      // must not decrease between the dead zone and full duty.
      const double at_ref = d.v_n(m.p_ref);
      if (!(std::abs(at_ref - 1.0) <= 1e-3)) {
        rep.fail(dbase + ".v_n", "v_n(p_ref = " + format_real(m.p_ref) + ") must be 1, Eq. (9) (got " +
                                     format_real(at_ref) + ")");
      }
      constexpr int kSamples = 64;
      double prev = d.v_n(d.deadzone);
      for (int k = 1; k <= kSamples; ++k) {
        const double p = d.deadzone + (1.0 - d.deadzone) * k / kSamples;
        const double v = d.v_n(p);
        if (!(v >= prev - 1e-12)) {
          rep.fail(dbase + ".v_n",
                   "must not decrease on [deadzone, 1] (falls at |p| = " + format_real(p) + ")");
        }
        prev = v;
      }
      // omega_m carries the direction: a positive duty must move theta up everywhere the fit is
      // valid, or the feedforward would push the joint the wrong way.
      for (int k = 0; k <= kSamples; ++k) {
        const double th = m.theta_min_rad + (m.theta_max_rad - m.theta_min_rad) * k / kSamples;
        const double omega = d.omega_m(th);
        const bool ok = dir == 0 ? omega > 0 : omega < 0;
        if (!ok) {
          rep.fail(dbase + ".omega_m_rad_s", std::string("must be ") + (dir == 0 ? "> 0" : "< 0") +
                                                 " on [theta_min, theta_max] (is " + format_real(omega) +
                                                 " rad/s at theta = " + deg_text(th) + " deg)");
        }
      }
    }
  }
}

// ---- writing ---------------------------------------------------------------------------------

class Writer {
 public:
  template <class F>
  void section(const char* key, const char* doc, F&& body) {
    line(std::string(key) + ":", doc);
    ++depth_;
    body();
    --depth_;
  }
  void real(const char* key, const double& x, const Range& r, const char* doc) {
    line(std::string(key) + ": " + format_real(x), with_unit(doc, r.unit));
  }
  void angle(const char* key, const double& rad, const Range&, const char* doc) {
    line(std::string(key) + ": " + format_degrees(rad), doc);
  }
  void integer(const char* key, const int& x, int, int, const char* doc) {
    line(std::string(key) + ": " + std::to_string(x), doc);
  }
  void address(const char* key, const std::uint8_t& x, const char* doc) {
    line(std::string(key) + ": " + format_hex(x), doc);
  }
  void sign(const char* key, const int& x, const char* doc) {
    line(std::string(key) + ": " + (x < 0 ? "-1" : "+1"), doc);
  }
  void text(const char* key, const std::string& x, TextRule, const char* doc) {
    line(std::string(key) + ": " + quote(x), doc);
  }
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>& choices, const char* doc) {
    for (const auto& c : choices) {
      if (c.value == x) line(std::string(key) + ": " + c.name, doc);
    }
  }
  void poly(const char* key, const Polynomial& p, const char* doc) {
    std::string s = std::string(key) + ": [";
    for (int i = 0; i <= p.degree; ++i) s += (i ? ", " : "") + format_real(p.c[static_cast<std::size_t>(i)]);
    line(s + "]", doc);
  }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  static std::string with_unit(const char* doc, const char* unit) {
    std::string d = doc ? doc : "";
    if (*unit && !d.empty()) d += std::string(" [") + unit + "]";
    return d;
  }
  void line(const std::string& text, const std::string& doc) {
    out_ += std::string(2 * static_cast<std::size_t>(depth_), ' ') + text;
    if (!doc.empty()) out_ += "  # " + doc;
    out_ += '\n';
  }
  void line(const std::string& text, const char* doc) { line(text, std::string(doc ? doc : "")); }
  std::string out_;
  int depth_ = 0;
};

// ---- flattening for comparison -----------------------------------------------------------------

using FieldValue = std::variant<double, long long, std::string, std::vector<double>>;

class Flattener {
 public:
  template <class F>
  void section(const char* key, const char*, F&& body) {
    path_.push_back(key);
    body();
    path_.pop_back();
  }
  void real(const char* key, const double& x, const Range&, const char*) { add(key, x); }
  void angle(const char* key, const double& x, const Range&, const char*) { add(key, x); }
  void integer(const char* key, const int& x, int, int, const char*) { add(key, static_cast<long long>(x)); }
  void address(const char* key, const std::uint8_t& x, const char*) { add(key, static_cast<long long>(x)); }
  void sign(const char* key, const int& x, const char*) { add(key, static_cast<long long>(x)); }
  void text(const char* key, const std::string& x, TextRule, const char*) { add(key, x); }
  template <class E, std::size_t N>
  void choice(const char* key, const E& x, const std::array<Choice<E>, N>&, const char*) {
    add(key, static_cast<long long>(x));
  }
  void poly(const char* key, const Polynomial& p, const char*) {
    std::vector<double> v;
    for (int i = 0; i <= std::clamp(p.degree, 0, Polynomial::kMaxDegree); ++i)
      v.push_back(p.c[static_cast<std::size_t>(i)]);
    add(key, static_cast<long long>(p.degree));
    add(key, std::move(v));
  }
  std::vector<std::pair<std::string, FieldValue>> fields;

 private:
  void add(const char* key, FieldValue v) {
    std::string p;
    for (const char* k : path_) p = join(p, k);
    fields.emplace_back(join(p, key), std::move(v));
  }
  std::vector<const char*> path_;
};

std::vector<std::pair<std::string, FieldValue>> flatten(const MachineConfig& c) {
  MachineConfig copy = c;  // describe() takes mutable references; the flattener only reads
  int schema = MachineConfig::kSchemaVersion;
  Flattener f;
  describe(f, copy, schema);
  return std::move(f.fields);
}

// Deeper than the deepest schema path (root, joint_model, joint, direction, coefficient list) is
// never valid; refusing it up front gives one clear message instead of a confusing type error.
constexpr int kMaxNesting = 5;

void check_nesting(const YAML::Node& n, int depth, const Reporter& rep) {
  if (!n.IsMap() && !n.IsSequence()) return;
  if (depth > kMaxNesting) {
    rep.fail(pos_of(n), "(document)",
             "nested " + std::to_string(depth) + " levels deep; the schema never nests more than " +
                 std::to_string(kMaxNesting));
  }
  for (auto it = n.begin(); it != n.end(); ++it) {
    if (n.IsMap()) {
      check_nesting(it->first, depth + 1, rep);
      check_nesting(it->second, depth + 1, rep);
    } else {
      check_nesting(*it, depth + 1, rep);
    }
  }
}

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& p) {
  throw std::system_error(errno, std::generic_category(), what + " " + p.string());
}

void write_all(int fd, const std::string& data, const std::filesystem::path& p) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw_errno("cannot write", p);
    }
    done += static_cast<std::size_t>(n);
  }
}

constexpr std::uintmax_t kMaxFileBytes = 1U << 20;

}  // namespace

// ---- public API ------------------------------------------------------------------------------

ConfigError::ConfigError(std::string file, int line, int column, std::string key_path, std::string rule)
    : std::runtime_error(file + ":" +
                         (line > 0 ? std::to_string(line) + ":" + std::to_string(column) + ":"
                                   : std::string(" (no position):")) +
                         " " + key_path + ": " + rule),
      file_(std::move(file)),
      line_(line),
      column_(column),
      key_path_(std::move(key_path)),
      rule_(std::move(rule)) {}

const char* to_string(SlopePgn p) noexcept {
  return p == SlopePgn::kSsi ? "ssi" : "ssi2";
}
const char* to_string(SlopeAxis a) noexcept {
  return a == SlopeAxis::kRoll ? "roll" : "pitch";
}

JointModels nominal_joint_models() {
  // plant-parameters.md, 20 t class: boom ~0.4 rad/s up / 0.7 down, stick 0.6-0.85 (out is the
  // cylinder's faster rod-side stroke), bucket ~0.8 curl / faster dump.
  JointModels m{nominal_joint_model(0.4, 0.7, 0.2, 0.6), nominal_joint_model(0.85, 0.6, 0.2, 0.6),
                nominal_joint_model(0.8, 1.0, 0.2, 0.6)};
  const JointLimits limits;
  for (std::size_t j = 0; j < 3; ++j) {
    m[j].theta_min_rad = limits.lower(static_cast<Eigen::Index>(j));
    m[j].theta_max_rad = limits.upper(static_cast<Eigen::Index>(j));
  }
  return m;
}

EstimatorConfig estimator_config(const MachineConfig& config) noexcept {
  EstimatorConfig e;
  e.arm = config.arm;
  e.sensor_period_s = 0.0;
  for (const SensorMapping& s : config.sensors.sensor)
    e.sensor_period_s = std::max(e.sensor_period_s, s.period_s);
  e.stale_periods = config.safety.sensor_stale_periods;
  e.max_jump_rad = config.safety.max_jump_rad;
  e.max_rate_rad_s = config.safety.max_sensor_rate_rad_s;
  e.frozen_time_s = config.safety.frozen_time_s;
  return e;
}

MachineConfig parse_machine_config(std::string_view yaml_text, const std::string& file_label) {
  Reporter rep(file_label);
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(std::string(yaml_text));
  } catch (const YAML::DeepRecursion& e) {
    rep.fail(pos_of(e.mark), "(document)",
             "nested deeper than the YAML parser allows (" + std::to_string(e.depth()) + " levels)");
  } catch (const YAML::Exception& e) {
    rep.fail(pos_of(e.mark), "(syntax)", "not valid YAML: " + e.msg);
  }
  if (docs.empty() || docs.front().IsNull()) {
    rep.fail(docs.empty() ? Pos{} : pos_of(docs.front()), "(document)",
             "file is empty (expected a mapping of machine settings)");
  }
  if (docs.size() > 1) rep.fail(pos_of(docs[1]), "(document)", "more than one YAML document");
  const YAML::Node& root = docs.front();
  if (!root.IsMap())
    rep.fail(pos_of(root), "(document)", "expected a mapping at the top level, got " + describe_node(root));
  check_nesting(root, 1, rep);

  MachineConfig c;
  int schema = 0;
  Reader reader(rep, root);
  describe(reader, c, schema);
  reader.finish();
  check_relations(c, rep);
  return c;
}

MachineConfig load_machine_config(const std::filesystem::path& file) {
  const std::string label = file.string();
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw ConfigError(label, 0, 0, "(file)",
                      "cannot open: " + (ec ? ec.message() : std::string(std::strerror(ENOENT))));
  }
  if (std::filesystem::is_directory(status)) {
    throw ConfigError(label, 0, 0, "(file)", "is a directory, expected a machine YAML file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw ConfigError(label, 0, 0, "(file)", "is not a regular file");
  }
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > kMaxFileBytes) {
    throw ConfigError(label, 0, 0, "(file)",
                      "is " + std::to_string(size) + " bytes, more than the 1 MiB a machine file may have");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(label, 0, 0, "(file)", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(label, 0, 0, "(file)", std::string("cannot read: ") + std::strerror(errno));
  return parse_machine_config(text.str(), label);
}

void validate_machine_config(const MachineConfig& config) {
  Reporter rep("<in-memory configuration>");
  MachineConfig copy = config;
  int schema = MachineConfig::kSchemaVersion;
  Checker checker(rep);
  describe(checker, copy, schema);
  check_relations(config, rep);
}

std::string to_yaml_string(const MachineConfig& config) {
  MachineConfig copy = config;
  int schema = MachineConfig::kSchemaVersion;
  Writer w;
  describe(w, copy, schema);
  return "# excavatord machine configuration. Every key is required; units are in the key names:\n"
         "# _deg degrees, _m metres, _s seconds, _rad_s rad/s. Frames and signs: docs/FRAMES.md.\n" +
         w.str();
}

void save_machine_config(const MachineConfig& config, const std::filesystem::path& file) {
  validate_machine_config(config);
  const std::string text = to_yaml_string(config);
  // The text must read back as the same configuration before it may replace a working file.
  const std::string diff =
      first_difference(parse_machine_config(text, file.string() + " (about to be saved)"), config);
  if (!diff.empty()) {
    throw ConfigError(file.string(), 0, 0, diff,
                      "internal error: the saved text would not read back identically");
  }

  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  std::string tmpl = file.string() + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw_errno("cannot create a temporary file next to", file);
  const std::filesystem::path tmp = tmpl;
  try {
    struct stat old {};
    const bool had_old = ::stat(file.c_str(), &old) == 0;
    const mode_t mode = had_old ? (old.st_mode & 07777) : 0644;
    if (::fchmod(fd, mode) != 0) throw_errno("cannot set the mode of", tmp);
    write_all(fd, text, tmp);
    if (::fsync(fd) != 0) throw_errno("cannot fsync", tmp);
    if (::close(fd) != 0) {
      throw_errno("cannot close", tmp);
    }
  } catch (...) {
    ::close(fd);  // harmless EBADF if it was already closed
    ::unlink(tmpl.c_str());
    throw;
  }
  try {
    struct stat old {};
    if (::stat(file.c_str(), &old) == 0) {
      // Keep the previous file as FILE.bak. A hard link is atomic and costs no copy; the rename
      // below then only swaps the name FILE to the new inode.
      const std::string bak = file.string() + ".bak";
      if (::unlink(bak.c_str()) != 0 && errno != ENOENT) throw_errno("cannot remove the old backup", bak);
      if (::link(file.c_str(), bak.c_str()) != 0) {
        std::error_code ec;
        std::filesystem::copy_file(file, bak, std::filesystem::copy_options::overwrite_existing, ec);
        if (ec) throw std::system_error(ec, "cannot keep the previous file as " + bak);
      }
    }
    if (::rename(tmpl.c_str(), file.c_str()) != 0) throw_errno("cannot rename the temporary file onto", file);
  } catch (...) {
    ::unlink(tmpl.c_str());
    throw;
  }
  // Make the rename itself durable.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::string first_difference(const MachineConfig& a, const MachineConfig& b) {
  const auto fa = flatten(a);
  const auto fb = flatten(b);
  for (std::size_t i = 0; i < fa.size() && i < fb.size(); ++i) {
    if (fa[i].first != fb[i].first || fa[i].second != fb[i].second) return fa[i].first;
  }
  return fa.size() == fb.size() ? std::string() : std::string("(field count)");
}

}  // namespace exc::core
