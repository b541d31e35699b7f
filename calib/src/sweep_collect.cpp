// exc-fit-joints collect (exc/calib/collect.hpp): the constant-duty runs through the daemon's
// calibration sweep task.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

#include "exc/calib/collect.hpp"

namespace exc::calib {
namespace {

constexpr double kMinMarginRad = 0.03;  // CalibrationSweepSettings::min_margin_rad
constexpr double kSpeedFactor = 1.5;    // CalibrationSweepSettings::speed_factor
constexpr double kStopTimeS = 0.3;      // control::LimitSettings::joint_stop_time_s
constexpr const char* kJointNames[3] = {"boom", "stick", "bucket"};

std::string fmt(double v, int digits = 2) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

}  // namespace

double sweep_margin_rad(const core::MachineConfig& m, int joint, double duty, double extra) {
  const auto j = static_cast<Eigen::Index>(joint);
  const double lo = m.limits.joints.lower[j], hi = m.limits.joints.upper[j];
  double w_max = 0.0;
  for (int k = 0; k <= 32; ++k) {
    const double w =
        std::abs(m.joint_model[static_cast<std::size_t>(joint)].velocity(lo + (hi - lo) * k / 32.0, duty));
    if (std::isfinite(w)) w_max = std::max(w_max, w);
  }
  return kMinMarginRad + kSpeedFactor * w_max * kStopTimeS + extra;
}

SweepRange sweep_range_above_ground(const core::MachineConfig& m, int joint, double ground_z_m,
                                    double clearance_m) {
  const core::JointLimits& lim = m.limits.joints;
  const auto j = static_cast<Eigen::Index>(joint);
  constexpr int kHold = 9, kScan = 60;
  SweepRange best;
  best.lo_rad = 0.0;
  best.hi_rad = -1.0;
  double best_len = 0.0;
  const Eigen::Index a = (j + 1) % 3, b = (j + 2) % 3;
  auto at = [&](Eigen::Index k, int i, int n) {
    const double span = lim.upper[k] - lim.lower[k];
    return lim.lower[k] + span * (0.1 + 0.8 * i / (n - 1));
  };
  for (int ia = 0; ia < kHold; ++ia) {
    for (int ib = 0; ib < kHold; ++ib) {
      core::JointVector t = core::JointVector::Zero();
      t[a] = at(a, ia, kHold);
      t[b] = at(b, ib, kHold);
      // The longest run of the swept joint's range with tip and stick end above the ground.
      double run_lo = 0.0, len = 0.0, lo = 0.0, hi = -1.0;
      bool in = false;
      for (int k = 0; k <= kScan; ++k) {
        t[j] = lim.lower[j] + (lim.upper[j] - lim.lower[j]) * k / kScan;
        const core::ArmPose p = core::forward_kinematics(m.arm, t);
        const bool clear = std::min(p.bucket_tip_m.y(), p.stick_end_m.y()) >= ground_z_m + clearance_m;
        if (clear && !in) run_lo = t[j];
        in = clear;
        if (clear && t[j] - run_lo > len) {
          len = t[j] - run_lo;
          lo = run_lo;
          hi = t[j];
        }
      }
      if (len > best_len + 1e-9) {
        best_len = len;
        best.lo_rad = lo;
        best.hi_rad = hi;
        for (Eigen::Index k = 0; k < 3; ++k) best.hold_rad[static_cast<std::size_t>(k)] = t[k];
      }
    }
  }
  return best;
}

namespace {

// One exc-fit-joints collect: the link, the options, the EXC_STATE of the runs so far and the
// range each joint is swept through. Its steps are the member functions, so collect() reads as the
// schedule; they share the recorded states, the ranges and the pause count, hence a class and not
// free functions.
class SweepCollect {
 public:
  SweepCollect(MachineLink& link, const core::MachineConfig& m, const SweepCollectOptions& o,
               const std::atomic<bool>* stop, const std::function<void(const std::string&)>& log)
      : link_(link),
        m_(m),
        o_(o),
        stop_(stop),
        log_(log),
        retry_{o.fault_wait_s, o.fault_clear_s, o.fault_retries, o.drive} {
    r_.data.label = "collect (" + link.describe() + ")";
  }

  SweepCollectResult collect() {
    std::string why;
    if (!engage_joint_teleop(link_, why)) return finish(why);
    t_start_ = time_s(*link_.state());
    // The range each joint is swept through (the soft limits; above the ground when it is given).
    const core::JointLimits& lim = m_.limits.joints;
    for (Eigen::Index j = 0; j < 3; ++j) {
      mid_[static_cast<std::size_t>(j)] = 0.5 * (lim.lower[j] + lim.upper[j]);
      lo_[static_cast<std::size_t>(j)] = lim.lower[j];
      hi_[static_cast<std::size_t>(j)] = lim.upper[j];
    }
    for (int joint = 0; joint < 3; ++joint) {
      if (!o_.joints[static_cast<std::size_t>(joint)]) continue;
      if (std::string w = sweep_joint(joint); !w.empty()) return finish(w);
    }
    r_.complete = true;
    return finish({});
  }

 private:
  void say(const std::string& line) const {
    if (log_) log_(line);
  }

  // The machine stopped and the fit's rows, by the one conversion the log reader uses too (a run
  // a fault ended is left out, and named; the rest is kept): every way out ends here.
  SweepCollectResult finish(std::string why) {
    r_.reason = std::move(why);
    stop_machine(link_);
    if (link_.state() && std::isfinite(t_start_)) r_.seconds = time_s(*link_.state()) - t_start_;
    StateRowOptions ro;
    ro.drop_interrupted = true;
    StateRowReport report;
    try {
      if (!states_.empty()) r_.data = sweep_data_from_states(states_, r_.data.label, "", ro, &report);
    } catch (const DataError& e) {
      r_.notes.push_back(std::string("no usable rows: ") + e.what());
    }
    for (const std::string& d : report.dropped) r_.notes.push_back("left out: " + d);
    for (std::size_t i = 1; i < r_.data.samples.size(); ++i) {
      const SweepSample& s = r_.data.samples[i];
      const double dt = s.t_s - r_.data.samples[i - 1].t_s;
      for (std::size_t j = 0; j < 3; ++j)
        if (s.duty[j] != 0.0) r_.motion_s[j] += dt;
    }
    return r_;
  }

  // The EXC_STATE messages of the last cycle, for sweep_data_from_states.
  void record() {
    for (const lcm::ArmStateSnapshot& s : link_.received()) {
      if (!states_.empty() && s.time_ns <= states_.back().time_ns) continue;
      StateSample smp;
      smp.time_ns = s.time_ns;
      smp.seq = s.seq;
      smp.theta_rad = s.theta;
      smp.omega_rad_s = s.omega;
      smp.duty = s.duty;
      smp.mode = static_cast<std::int8_t>(s.mode);
      smp.fault_code = s.fault_code;
      smp.fault_text = s.fault_text_view();
      smp.source = static_cast<int>(states_.size()) + 1;
      states_.push_back(std::move(smp));
    }
  }

  // One sweep task: returns "" to go on (the run ended, whatever the daemon's reason), or the
  // reason to stop the procedure.
  std::string run(int joint, double duty, double max_s) {
    const auto j = static_cast<std::size_t>(joint);
    const double margin = sweep_margin_rad(m_, joint, duty, o_.margin_extra_rad);
    const double theta_stop = duty > 0 ? hi_[j] - margin : lo_[j] + margin;
    const double params[3] = {static_cast<double>(joint), duty, theta_stop};
    const std::int64_t seq = link_.send_task(kTaskCalibrationSweep, params);
    if (seq == 0) return "could not send the sweep task";
    ++r_.runs;
    const std::string what =
        std::string(kJointNames[joint]) + " at " + fmt(duty) + " to " + fmt(theta_stop, 3) + " rad";
    TaskRunWatch w;
    w.seq = seq;
    w.name = "the sweep " + what;
    w.label = "sweep " + what;
    // The daemon ends a run by itself within its max_duration_s (150 s); a stage-2 run is
    // cancelled after max_s. Past that something is wrong: stop.
    w.timeout_s = std::min(max_s, 170.0) + 30.0;
    w.cancel_after_s = max_s;
    w.after_s = o_.after_run_s;
    return watch_task_run(
        link_, w, stop_, [this] { record(); }, [this](const std::string& l) { say(l); },
        [&](const TaskStatus& ts) {
          if (ts.state == kStateRejected || ts.state == kStateFailed)
            r_.notes.push_back(what + ": " + ts.message);
        });
  }

  // A fault that may clear (a stale inclinometer) pauses the schedule: neutral, wait for it to
  // clear (bounded), enable again, back to where the step started, and the step again. The run it
  // interrupted stays in the record, marked by the fault, and the fit's rows leave it out.
  std::string retrying(const std::function<std::string()>& step) {
    return retry_through_faults(
        link_, m_, retry_, stop_, [this](const std::string& l) { say(l); }, r_.pauses, step);
  }

  [[nodiscard]] bool done_before(int joint, double duty) const {
    return std::any_of(o_.done_runs.begin(), o_.done_runs.end(), [&](const std::pair<int, double>& d) {
      return d.first == joint && std::abs(d.second - duty) < 1e-9;
    });
  }

  std::string sweep(int joint, double duty, double max_s) {
    if (done_before(joint, duty)) {
      say("sweep " + std::string(kJointNames[joint]) + " at " + fmt(duty) + ": in the resumed data, skipped");
      return {};
    }
    return retrying([&] { return run(joint, duty, max_s); });
  }

  // Where joint's sweeps start: near the lower limit, the others at mid-range; with the ground
  // given, the others where the bucket stays highest over the sweep, and the sweep (lo_, hi_) only
  // where it stays above. "" or why the joint cannot be swept.
  std::string start_pose(int joint, std::array<double, 3>& start, double& low_start) {
    const auto j = static_cast<std::size_t>(joint);
    start = mid_;
    if (std::isfinite(o_.ground_z_m)) {
      const SweepRange sr = sweep_range_above_ground(m_, joint, o_.ground_z_m, o_.ground_clearance_m);
      if (!(sr.hi_rad > sr.lo_rad))
        return std::string("the ") + kJointNames[joint] +
               " cannot be swept with the bucket above the ground (--ground-z-m): no pose of the other "
               "joints keeps it clear";
      start = sr.hold_rad;
      lo_[j] = sr.lo_rad;
      hi_[j] = sr.hi_rad;
      say(std::string(kJointNames[joint]) + ": swept from " + fmt(sr.lo_rad, 3) + " to " + fmt(sr.hi_rad, 3) +
          " rad, the bucket kept above the ground");
    }
    low_start = lo_[j] + sweep_margin_rad(m_, joint, -o_.p_ref, o_.margin_extra_rad) + 0.02;
    start[j] = low_start;
    return {};
  }

  // Every sweep of one joint: to its start, stage 1 (+p_ref through the range, -p_ref back), then
  // stage 2 (each level up then down, from near the lower limit). "" or why to stop.
  std::string sweep_joint(int joint) {
    const auto j = static_cast<std::size_t>(joint);
    std::array<double, 3> start{};
    double low_start = 0.0;
    if (std::string w = start_pose(joint, start, low_start); !w.empty()) return w;
    bool all_done = done_before(joint, o_.p_ref) && done_before(joint, -o_.p_ref);
    for (const double level : o_.levels)
      if (std::abs(level - o_.p_ref) >= 1e-9)
        all_done = all_done && done_before(joint, level) && done_before(joint, -level);
    if (all_done) {
      say(std::string(kJointNames[joint]) + ": every run in the resumed data, skipped");
      return {};
    }
    say(std::string(kJointNames[joint]) + ": to the start, " + format_theta_deg(start));
    if (std::string w = retrying([&] { return drive_to(link_, m_, start, o_.drive, stop_); }); !w.empty())
      return "to the start of the " + std::string(kJointNames[joint]) + " sweeps: " + w;
    for (const double duty : {o_.p_ref, -o_.p_ref})
      if (std::string w = sweep(joint, duty, 1e9); !w.empty()) return w;
    for (const double level : o_.levels) {
      if (std::abs(level - o_.p_ref) < 1e-9) continue;
      const double here = link_.state()->theta[j];
      if (here > low_start + 0.3 * (hi_[j] - lo_[j])) {
        std::array<double, 3> back = link_.state()->theta;
        back[j] = low_start;
        if (std::string w = retrying([&] { return drive_to(link_, m_, back, o_.drive, stop_); }); !w.empty())
          return w;
      }
      for (const double duty : {level, -level})
        if (std::string w = sweep(joint, duty, o_.run_s); !w.empty()) return w;
    }
    return {};
  }

  MachineLink& link_;
  const core::MachineConfig& m_;
  const SweepCollectOptions& o_;
  const std::atomic<bool>* stop_;
  const std::function<void(const std::string&)>& log_;
  const FaultRetry retry_;
  SweepCollectResult r_;
  double t_start_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<StateSample> states_;  // EXC_STATE of the runs, for sweep_data_from_states
  std::array<double, 3> mid_{}, lo_{}, hi_{};
};

}  // namespace

SweepCollectResult collect_sweeps(MachineLink& link, const core::MachineConfig& m,
                                  const SweepCollectOptions& o, const std::atomic<bool>* stop,
                                  const std::function<void(const std::string&)>& log) {
  return SweepCollect(link, m, o, stop, log).collect();
}

}  // namespace exc::calib

namespace exc::calib {

std::vector<std::pair<int, double>> runs_in(const SweepData& data, double min_s) {
  std::vector<std::pair<int, double>> out;
  const auto& s = data.samples;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    for (std::size_t i = 0; i < s.size();) {
      const double p = s[i].duty[k];
      auto alone = [&](std::size_t n) {
        return s[n].duty[k] == p && s[n].duty[(k + 1) % 3] == 0.0 && s[n].duty[(k + 2) % 3] == 0.0;
      };
      if (p == 0.0 || !alone(i)) {
        ++i;
        continue;
      }
      const std::size_t b = i;
      while (i < s.size() && alone(i)) ++i;
      const bool known = std::any_of(out.begin(), out.end(), [&](const std::pair<int, double>& r) {
        return r.first == j && r.second == p;
      });
      if (!known && s[i - 1].t_s - s[b].t_s >= min_s) out.emplace_back(j, p);
    }
  }
  return out;
}

SweepData append_sweeps(const SweepData& resumed, const SweepData& more) {
  SweepData out = resumed;
  double shift = 0.0;
  if (!resumed.samples.empty() && !more.samples.empty() &&
      more.samples.front().t_s <= resumed.samples.back().t_s)
    shift = resumed.samples.back().t_s - more.samples.front().t_s + 1.0;
  for (std::size_t i = 0; i < more.samples.size(); ++i) {
    SweepSample smp = more.samples[i];
    smp.t_s += shift;
    out.samples.push_back(smp);
    out.lines.push_back(i < more.lines.size() ? more.lines[i] : 0);
  }
  return out;
}

}  // namespace exc::calib
