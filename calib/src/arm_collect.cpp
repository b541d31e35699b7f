// exc-calibrate-arm collect (exc/calib/collect.hpp): the poses of a plan through the daemon.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <iomanip>
#include <istream>
#include <limits>
#include <map>
#include <numbers>
#include <ostream>
#include <random>
#include <sstream>

#include "exc/calib/collect.hpp"
#include "exc/core/decimal.hpp"

namespace exc::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

bool sensors_ok(const lcm::ArmStateSnapshot& s) {
  return std::all_of(s.sensor_health.begin(), s.sensor_health.end(), [](int h) { return h == 0; });
}

// One procedure run: the link, the options, and how to check and hold the machine each cycle.
class ArmRun {
 public:
  ArmRun(MachineLink& link, const core::MachineConfig& m, const ArmCollectOptions& o,
         const std::atomic<bool>* stop)
      : link_(link), m_(m), o_(o), stop_(stop) {}

  // One cycle: in drive mode the current demand goes out first (the daemon stops the arm when
  // teleop samples stop coming). Returns the reason to stop, or "".
  std::string step(const std::array<double, 3>& axes = {0, 0, 0}) {
    if (o_.drive) return drive_step(link_, axes, stop_);
    if (!link_.advance()) return "the daemon went silent (" + link_.describe() + ")";
    if (stop_ != nullptr && stop_->load()) return "stop requested (Ctrl-C)";
    if (!sensors_ok(*link_.state()))
      return "an inclinometer is not healthy (" + std::string(link_.state()->fault_text_view()) + ")";
    return {};
  }

  std::string drive_to(const PlannedPose& p) {
    DriveOptions d;
    d.tolerance_rad = {o_.tolerance_rad, o_.tolerance_rad, o_.tolerance_rad};
    d.gain_per_s = o_.drive_gain_per_s;
    d.max_axis = o_.max_axis;
    d.timeout_s = o_.move_timeout_s;
    const std::string why =
        calib::drive_to(link_, m_, {p.theta_rad[0], p.theta_rad[1], p.theta_rad[2]}, d, stop_);
    if (why.empty()) return why;
    // Where the bucket is: what a blocked arm most often meets is the ground.
    std::ostringstream m;
    m << std::fixed << std::setprecision(2);
    if (link_.state() && link_.state()->mode != kModeFault) {
      const core::ArmPose target = core::forward_kinematics(m_.arm, p.theta_rad);
      m << "; tip at z = " << link_.state()->tip_z
        << " m (EXC_STATE), the target puts it at z = " << target.bucket_tip_m.y() << " m";
      if (std::isfinite(o_.ground_z_m) && target.bucket_tip_m.y() < o_.ground_z_m)
        m << ", " << o_.ground_z_m - target.bucket_tip_m.y() << " m below the ground (z = " << o_.ground_z_m
          << " m)";
      if (link_.truth() && link_.truth()->tip_depth_m > 0.0)
        m << "; EXC_SIM_TRUTH: the tip is " << link_.truth()->tip_depth_m << " m deep in the soil";
    }
    return "pose " + p.id + ": " + why + m.str();
  }

  // Waits for a still window and averages over it (one step: the window that is judged still is
  // the one averaged, so nothing the arm did before it comes to rest reaches the data). A sliding
  // window of average_s of EXC_STATE, judged each cycle on the inclinometers' own phi
  // (measure_stillness); its mean phi and theta, and the mean truth of the same cycles, are the
  // pose. Returns the reason to stop, or "".
  std::string still_average(core::SensorAngles& phi, Eigen::Vector2d& stick_end, Eigen::Vector2d& tip,
                            std::array<double, 3>& theta, Stillness& judged, double& waited_s) {
    struct Truth {
      double time_s;
      Eigen::Vector2d stick_end, tip;
    };
    std::vector<lcm::ArmStateSnapshot> window;
    std::deque<Truth> truths;
    const double t0 = time_s(*link_.state());
    for (;;) {
      if (std::string why = step(); !why.empty()) return why;
      for (const lcm::ArmStateSnapshot& s : link_.received()) window.push_back(s);
      const double now = time_s(*link_.state());
      if (link_.truth()) truths.push_back({now, link_.truth()->stick_end_m, link_.truth()->tip_m});
      // Keep (now - average_s, now]: about average_s * 100 Hz messages.
      const auto old = std::find_if(window.begin(), window.end(), [&](const lcm::ArmStateSnapshot& s) {
        return time_s(s) > now - o_.average_s;
      });
      window.erase(window.begin(), old);
      while (!truths.empty() && truths.front().time_s <= now - o_.average_s) truths.pop_front();
      if (now - t0 >= o_.average_s && !window.empty()) {
        judged = measure_stillness(window);
        if (judged.still(o_)) break;
      }
      if (now - t0 > o_.still_timeout_s + o_.average_s)
        return "the arm did not come to rest within " + std::to_string(static_cast<int>(o_.still_timeout_s)) +
               " s: " +
               (window.empty() ? std::string("no EXC_STATE") : measure_stillness(window).describe(o_));
    }
    waited_s = time_s(*link_.state()) - t0;
    for (int k = 0; k < 4; ++k) phi[k] = judged.mean_rad[static_cast<std::size_t>(k)];
    theta = {0, 0, 0};
    for (const lcm::ArmStateSnapshot& s : window)
      for (std::size_t j = 0; j < 3; ++j) theta[j] += s.theta[j] / static_cast<double>(window.size());
    stick_end.setZero();
    tip.setZero();
    for (const Truth& t : truths) {
      stick_end += t.stick_end / static_cast<double>(truths.size());
      tip += t.tip / static_cast<double>(truths.size());
    }
    if (o_.sim_truth && truths.empty())
      return "--sim-truth: no EXC_SIM_TRUTH from the machine (is it simulated?)";
    return {};
  }

 private:
  MachineLink& link_;
  const core::MachineConfig& m_;
  const ArmCollectOptions& o_;
  const std::atomic<bool>* stop_;
};

}  // namespace

Stillness measure_stillness(std::span<const lcm::ArmStateSnapshot> window) {
  Stillness st;
  st.samples = static_cast<int>(window.size());
  if (window.empty()) return st;
  st.span_s = time_s(window.back()) - time_s(window.front());
  const double n = static_cast<double>(window.size());
  double tm = 0.0;
  for (const lcm::ArmStateSnapshot& s : window) tm += time_s(s) / n;
  double stt = 0.0;
  for (const lcm::ArmStateSnapshot& s : window) stt += (time_s(s) - tm) * (time_s(s) - tm);
  for (std::size_t k = 0; k < 4; ++k) {
    // Unwrapped against the first sample: remainder() gives the nearest representation of the
    // difference, so a reading just past +pi counts as just past, not as 2 pi less.
    const double ref = window.front().phi[k];
    auto d = [&](const lcm::ArmStateSnapshot& s) {
      return std::remainder(s.phi[k] - ref, 2.0 * std::numbers::pi);
    };
    double dm = 0.0;
    for (const lcm::ArmStateSnapshot& s : window) dm += d(s) / n;
    double sty = 0.0;
    for (const lcm::ArmStateSnapshot& s : window) sty += (time_s(s) - tm) * (d(s) - dm);
    const double slope = stt > 0.0 ? sty / stt : 0.0;
    double ss = 0.0;
    for (const lcm::ArmStateSnapshot& s : window) {
      const double r = d(s) - dm - slope * (time_s(s) - tm);
      ss += r * r;
    }
    st.slope_rad_s[k] = slope;
    st.rms_rad[k] = std::sqrt(ss / n);
    st.mean_rad[k] = std::remainder(ref + dm, 2.0 * std::numbers::pi);
  }
  return st;
}

bool Stillness::still(const ArmCollectOptions& o) const {
  if (samples < 3) return false;
  for (std::size_t k = 0; k < 4; ++k)
    if (!(std::abs(slope_rad_s[k]) < o.still_slope_rad_s) || !(rms_rad[k] < o.still_rms_rad)) return false;
  return true;
}

std::string Stillness::describe(const ArmCollectOptions& o) const {
  static constexpr const char* kSensor[4] = {"boom", "stick", "bucket", "cab"};
  std::size_t worst = 0;
  double worst_ratio = -1.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const double ratio =
        std::max(std::abs(slope_rad_s[k]) / o.still_slope_rad_s, rms_rad[k] / o.still_rms_rad);
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = k;
    }
  }
  std::ostringstream out;
  out << std::fixed << std::setprecision(4) << kSensor[worst] << " phi moves at " << slope_rad_s[worst]
      << " rad/s, RMS " << rms_rad[worst] << " rad about that line over " << std::setprecision(2) << span_s
      << " s (" << samples << " samples; still: below " << std::setprecision(4) << o.still_slope_rad_s
      << " rad/s and " << o.still_rms_rad << " rad)";
  return out.str();
}

void StreamOperator::say(const std::string& text) {
  out_ << text << "\n" << std::flush;
}

std::optional<std::string> StreamOperator::ask(const std::string& prompt) {
  out_ << prompt << std::flush;
  std::string line;
  if (!std::getline(in_, line)) return std::nullopt;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

std::optional<Eigen::Vector2d> parse_displacement(const std::string& text, const std::string& where,
                                                  std::string& error) {
  std::array<double, 2> v{};
  std::size_t i = 0;
  auto blank = [&](char c) { return c == ' ' || c == '\t'; };
  auto fail = [&](std::size_t col, const std::string& rule) -> std::optional<Eigen::Vector2d> {
    error = where + ":" + std::to_string(col + 1) + ": " + rule + ", got '" + text + "'";
    return std::nullopt;
  };
  for (std::size_t k = 0; k < 2; ++k) {
    while (i < text.size() && blank(text[i])) ++i;
    if (k == 1 && i < text.size() && text[i] == ',') {
      ++i;
      while (i < text.size() && blank(text[i])) ++i;
    }
    if (i >= text.size()) return fail(i, "expected two numbers DX DZ in metres");
    // The number's characters, then the one number grammar (exc/core/decimal.hpp) on them.
    std::size_t end = i;
    while (end < text.size() && std::strchr("+-.0123456789eE", text[end]) != nullptr) ++end;
    const std::string_view word = std::string_view(text).substr(i, end - i);
    const core::DecimalStatus st = core::parse_decimal(word, v[k]);
    // "nan", "inf": letters, so not in `word`.
    const bool non_finite =
        st == core::DecimalStatus::kNotFinite ||
        (word.empty() && (text.compare(i, 3, "nan") == 0 || text.compare(i, 3, "inf") == 0));
    if (non_finite || (st == core::DecimalStatus::kOk && std::abs(v[k]) > 50.0))
      return fail(i, std::string(k == 0 ? "DX" : "DZ") + ": must be finite and within +/-50 m");
    if (st != core::DecimalStatus::kOk)
      return fail(i, std::string(k == 0 ? "DX" : "DZ") + ": " + core::describe(st));
    if (end < text.size() && !blank(text[end]) && text[end] != ',')
      return fail(end, std::string(k == 0 ? "DX" : "DZ") + ": unexpected character after the number");
    i = end;
  }
  while (i < text.size() && blank(text[i])) ++i;
  if (i != text.size()) return fail(i, "unexpected text after DX DZ");
  return Eigen::Vector2d(v[0], v[1]);
}

std::string resume_refs_csv(const ArmResume& r) {
  std::ostringstream o;
  o << std::setprecision(17);
  for (std::size_t k = 0; k < 2; ++k) {
    if (!r.has_ref[k]) continue;
    o << "# resume-ref," << to_string(static_cast<MeasuredPoint>(k)) << ',' << r.ref_m[k].x() << ','
      << r.ref_m[k].y() << '\n';
  }
  return o.str();
}

ArmResume load_arm_resume(const std::filesystem::path& partial) {
  const CsvFile f = read_csv(partial);
  ArmResume r;
  r.data = parse_arm_data(f);
  // The reference lines are comments to every other reader; read them from the raw text.
  std::ifstream in(partial, std::ios::binary);
  std::string line;
  int n = 0;
  while (std::getline(in, line) && n < 100000) {
    ++n;
    if (line.rfind("# resume-ref,", 0) != 0) continue;
    const CsvFile row = parse_csv(line.substr(2), partial.string() + ":" + std::to_string(n));
    if (row.rows.empty() || row.rows[0].fields.size() != 4)
      throw DataError(partial.string(), n, 0, "resume-ref: expected POINT,X_M,Z_M");
    const std::string& point = row.rows[0].fields[1].text;
    const std::size_t k = point == "tip" ? 1 : (point == "stick_end" ? 0 : 2);
    if (k > 1) throw DataError(partial.string(), n, 0, "resume-ref: point must be stick_end or tip");
    r.ref_m[k] = {field_real(row, row.rows[0], 2, "x_m"), field_real(row, row.rows[0], 3, "z_m")};
    r.has_ref[k] = true;
  }
  return r;
}

namespace {

// What one pose gave: the averaged angles, the truth of the same cycles and how it was judged.
struct PoseReading {
  Eigen::Vector2d stick_end, tip;
  std::array<double, 3> theta{};
  Stillness judged;
  double waited_s = 0.0;
};

// One exc-calibrate-arm collect: the link, the plan, the operator and the data so far. Its steps
// are the member functions, so collect() reads as the procedure; they share the poses taken, the
// first pose of each point (what every displacement is measured from) and the typed-line count,
// hence a class and not free functions.
class ArmCollect {
 public:
  ArmCollect(MachineLink& link, const core::MachineConfig& machine, const Plan& plan,
             const ArmCollectOptions& o, Operator& op, const std::atomic<bool>* stop)
      : link_(link),
        machine_(machine),
        plan_(plan),
        o_(o),
        op_(op),
        stop_(stop),
        run_(link, machine, o, stop),
        rng_(o.seed),
        noise_(0.0, o.noise_m) {
    r_.poses_planned = static_cast<int>(plan.poses.size());
    r_.data.label = "collect (" + link.describe() + ")";
  }

  ArmCollectResult collect(const std::function<void(const ArmResume&)>& on_pose, const ArmResume* resume) {
    // Every pose checked before anything moves (the operator is not sent to boom 80 deg when the
    // file allows 58, nor the tool into the ground).
    for (const PlannedPose& p : plan_.poses)
      if (std::string why = unreachable_reason(machine_, p, o_.ground_z_m, 0.1); !why.empty())
        return finish(why + ": refused before anything moved");
    if (resume != nullptr)
      if (std::string why = take_resumed(*resume); !why.empty()) return finish(why);
    if (std::string why = connect(); !why.empty()) return finish(why);
    t_start_ = time_s(*link_.state());
    r_.reached_theta_rad.reserve(plan_.poses.size());
    for (const PlannedPose& p : plan_.poses) {
      if (taken(p.id)) continue;
      if (std::string why = take_pose(p); !why.empty()) return finish(why);
      r_.resume.data = r_.data;
      if (on_pose) on_pose(r_.resume);
    }
    r_.complete = true;
    return finish({});
  }

 private:
  // The machine stopped and the result's figures: every way out of the procedure ends here.
  ArmCollectResult finish(std::string why) {
    const bool interrupted = stop_ != nullptr && stop_->load() && !why.empty();
    r_.reason = interrupted ? "stop requested (Ctrl-C)" : std::move(why);
    stop_machine(link_);
    if (link_.state() && std::isfinite(t_start_)) r_.seconds = time_s(*link_.state()) - t_start_;
    r_.resume.data = r_.data;
    return r_;
  }

  // The poses taken before, as they were; the displacements go on against the same first poses.
  std::string take_resumed(const ArmResume& resume) {
    r_.data.poses = resume.data.poses;
    r_.data.pairs = resume.data.pairs;
    for (std::size_t i = 0; i < r_.data.poses.size(); ++i) {
      const auto k = static_cast<std::size_t>(r_.data.poses[i].point);
      if (first_[k] < 0) first_[k] = static_cast<int>(i);
    }
    for (std::size_t k = 0; k < 2; ++k) {
      if (first_[k] < 0) continue;
      if (o_.sim_truth && !resume.has_ref[k])
        return "--resume: the partial file has no resume-ref line for " +
               std::string(to_string(static_cast<MeasuredPoint>(k))) +
               " (its --sim-truth reference position); collect those poses again";
      first_pos_[k] = resume.ref_m[k];
      r_.resume.has_ref[k] = true;
      r_.resume.ref_m[k] = first_pos_[k];
    }
    return {};
  }

  [[nodiscard]] bool taken(const std::string& id) const {
    return std::any_of(r_.data.poses.begin(), r_.data.poses.end(),
                       [&](const CalibPose& c) { return c.id == id; });
  }

  // Driving: take control (an enable, joint teleop). Listening: wait for the daemon's state.
  std::string connect() {
    if (o_.drive) {
      std::string why;
      if (!engage_joint_teleop(link_, why)) return why;
      return {};
    }
    for (int i = 0; i < 300 && !link_.state(); ++i)
      if (!link_.advance() && !link_.state()) break;
    if (!link_.state()) return "no EXC_STATE from the daemon (" + link_.describe() + ")";
    return {};
  }

  std::string pause(const std::string& pose_id, const std::string& why) {
    std::string cant = pause_for_fault(link_, why, o_.fault_wait_s, o_.fault_clear_s, o_.drive, stop_,
                                       [&](const std::string& l) { op_.say(l); });
    if (!cant.empty()) return cant;
    ++r_.pauses;
    op_.say(o_.drive ? "pose " + pose_id + ": retrying the pose"
                     : "pose " + pose_id + ": enable your station again and bring the arm back");
    return {};
  }

  // The arm to pose p (driven, or by the operator), then a still window averaged into cp and
  // reading; a fault that may clear pauses and the pose is tried again (up to fault_retries).
  std::string reach_and_average(const PlannedPose& p, CalibPose& cp, PoseReading& reading) {
    const std::array<double, 3> target{p.theta_rad[0], p.theta_rad[1], p.theta_rad[2]};
    for (int faults = 0;; ++faults) {
      std::string why;
      if (o_.drive) {
        why = run_.drive_to(p);
      } else {
        op_.say("pose " + p.id + ": bring the arm to " + format_theta_deg(target) + " (now " +
                format_theta_deg(link_.state()->theta) + ")" +
                (p.point == MeasuredPoint::kTip ? ", boom and stick held, only the bucket turned" : ""));
        const std::optional<std::string> ans = op_.ask("press Enter when the arm is there (q to stop): ");
        ++typed_lines_;
        if (!ans) return "end of input at pose " + p.id;
        if (*ans == "q" || *ans == "Q") return "stopped by the operator at pose " + p.id;
      }
      if (why.empty()) {
        why = run_.still_average(cp.phi_rad, reading.stick_end, reading.tip, reading.theta, reading.judged,
                                 reading.waited_s);
        if (!why.empty()) why = "pose " + p.id + ": " + why;
      }
      if (why.empty()) return {};
      if (!transient_fault(link_, stop_, o_.drive) || faults >= o_.fault_retries)
        return faults >= o_.fault_retries && transient_fault(link_, stop_, o_.drive)
                   ? why + " (fault " + std::to_string(faults + 1) + " on this pose: giving up)"
                   : why;
      if (std::string cant = pause(p.id, why); !cant.empty()) return cant;
    }
  }

  // The displacement of pose p from the first pose of its point: the truth plus noise with
  // --sim-truth, else typed by the operator (attempts tries). "" or why to stop.
  std::string displacement(const PlannedPose& p, const Eigen::Vector2d& truth_pos, Displacement& disp) {
    const auto k = static_cast<std::size_t>(p.point);
    if (o_.sim_truth) {
      disp.delta_m = truth_pos - first_pos_[k] + Eigen::Vector2d(noise_(rng_), noise_(rng_));
      return {};
    }
    const char* point = p.point == MeasuredPoint::kTip ? "bucket tip" : "stick end";
    const std::string& ref = r_.data.poses[static_cast<std::size_t>(first_[k])].id;
    for (int attempt = 0; attempt < o_.attempts; ++attempt) {
      const std::optional<std::string> line =
          op_.ask("pose " + p.id + ": how far did the " + point + " move from " + ref +
                  "? DX DZ in metres (x away from the cab, z up): ");
      ++typed_lines_;
      if (!line) return "end of input at pose " + p.id + " (its displacement was not taken)";
      if (*line == "q" || *line == "Q") return "stopped by the operator at pose " + p.id;
      std::string error;
      const auto v = parse_displacement(*line, "stdin:" + std::to_string(typed_lines_), error);
      if (v) {
        disp.delta_m = *v;
        return {};
      }
      op_.say(error);
    }
    return "pose " + p.id + ": no valid displacement after " + std::to_string(o_.attempts) + " attempts";
  }

  // One pose of the plan: reached, averaged, its displacement from the first pose of its point (the
  // first one of each point is that reference) and recorded. "" or why to stop.
  std::string take_pose(const PlannedPose& p) {
    CalibPose cp;
    cp.id = p.id;
    cp.point = p.point;
    PoseReading reading;
    if (std::string why = reach_and_average(p, cp, reading); !why.empty()) return why;
    const auto k = static_cast<std::size_t>(p.point);
    const Eigen::Vector2d truth_pos = p.point == MeasuredPoint::kTip ? reading.tip : reading.stick_end;
    const int idx = static_cast<int>(r_.data.poses.size());
    cp.line = idx + 2;
    std::optional<Displacement> disp;
    if (first_[k] >= 0) {
      disp.emplace();
      disp->a = idx;
      disp->b = first_[k];
      if (std::string why = displacement(p, truth_pos, *disp); !why.empty()) return why;
    } else {
      first_[k] = idx;
      first_pos_[k] = truth_pos;
      if (o_.sim_truth) {
        r_.resume.has_ref[k] = true;
        r_.resume.ref_m[k] = truth_pos;
      }
    }
    r_.data.poses.push_back(cp);
    if (disp) {
      disp->line = cp.line;
      r_.data.pairs.push_back(*disp);
    }
    r_.reached_theta_rad.push_back(reading.theta);
    r_.stillness.push_back(reading.judged);
    r_.wait_still_s.push_back(reading.waited_s);
    op_.say("pose " + p.id + " taken at " + format_theta_deg(reading.theta) + " (" +
            std::to_string(r_.data.poses.size()) + "/" + std::to_string(plan_.poses.size()) + ")");
    return {};
  }

  MachineLink& link_;
  const core::MachineConfig& machine_;
  const Plan& plan_;
  const ArmCollectOptions& o_;
  Operator& op_;
  const std::atomic<bool>* stop_;
  ArmRun run_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_;
  ArmCollectResult r_;
  double t_start_ = std::numeric_limits<double>::quiet_NaN();
  std::array<int, 2> first_{-1, -1};  // the first pose of each point: what displacements are from
  std::array<Eigen::Vector2d, 2> first_pos_{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  int typed_lines_ = 0;
};

}  // namespace

ArmCollectResult collect_arm(MachineLink& link, const core::MachineConfig& machine, const Plan& plan,
                             const ArmCollectOptions& o, Operator& op,
                             const std::atomic<bool>* stop_requested,
                             const std::function<void(const ArmResume&)>& on_pose, const ArmResume* resume) {
  return ArmCollect(link, machine, plan, o, op, stop_requested).collect(on_pose, resume);
}

Plan load_plan(const std::filesystem::path& file) {
  const CsvFile f = read_csv(file);
  expect_format(f, "exc-arm-plan", 1);
  Plan plan;
  std::map<std::string, int> seen;
  for (std::size_t i = 1; i < f.rows.size(); ++i) {
    const CsvRow& row = f.rows[i];
    if (row.fields[0].text != "plan")
      throw DataError(f.label, row.line, row.fields[0].column,
                      "expected a 'plan' row, got '" + row.fields[0].text + "'");
    if (row.fields.size() != 6)
      throw DataError(f.label, row.line, 0,
                      "plan: expected 6 fields (plan,ID,POINT,THETA1_DEG,THETA2_DEG,THETA3_DEG), got " +
                          std::to_string(row.fields.size()));
    PlannedPose p;
    p.id = row.fields[1].text;
    const bool id_ok =
        !p.id.empty() && p.id.size() <= 64 && std::all_of(p.id.begin(), p.id.end(), [](char c) {
          return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
        });
    if (!id_ok)
      throw DataError(f.label, row.line, row.fields[1].column,
                      "pose id: '" + p.id + "' must be 1-64 characters of [A-Za-z0-9_.-]");
    if (!seen.emplace(p.id, row.line).second)
      throw DataError(f.label, row.line, row.fields[1].column,
                      "pose id: '" + p.id + "' already used on line " + std::to_string(seen[p.id]));
    const std::string& point = row.fields[2].text;
    if (point == "stick_end")
      p.point = MeasuredPoint::kStickEnd;
    else if (point == "tip")
      p.point = MeasuredPoint::kTip;
    else
      throw DataError(f.label, row.line, row.fields[2].column,
                      "point: '" + point + "' must be stick_end or tip");
    static constexpr const char* kTheta[3] = {"theta1_deg", "theta2_deg", "theta3_deg"};
    for (int j = 0; j < 3; ++j) {
      const double deg = field_real(f, row, static_cast<std::size_t>(3 + j), kTheta[j]);
      if (std::abs(deg) > 360.0)
        throw DataError(f.label, row.line, row.fields[static_cast<std::size_t>(3 + j)].column,
                        std::string(kTheta[j]) + ": must be within +/-360");
      p.theta_rad[j] = deg * kDeg;
    }
    plan.poses.push_back(p);
  }
  if (plan.poses.empty()) throw DataError(f.label, f.last_line, 0, "the plan has no poses");
  return plan;
}

}  // namespace exc::calib
