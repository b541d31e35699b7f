// exc-fit-joints collect-timing (exc/calib/valve_timing.hpp): the valve-timing excitations through
// the daemon's calibration sweep task with a timed duty profile.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "exc/calib/valve_timing.hpp"

namespace exc::calib {
namespace {

constexpr const char* kJointNames[3] = {"boom", "stick", "bucket"};
// control::kMinSweepDutyOfDeadzone: the daemon refuses a first level below a third of the file's
// dead zone (exc_calib does not depend on the control room).
constexpr double kMinDutyOfDeadzone = 1.0 / 3.0;

}  // namespace

std::array<double, 3> timing_start_pose(const core::MachineConfig& m, int joint, double posture_fraction) {
  const core::JointLimits& lim = m.limits.joints;
  std::array<double, 3> pose{};
  for (Eigen::Index k = 0; k < 3; ++k) {
    const double f = k == joint ? 0.5 : posture_fraction;
    pose[static_cast<std::size_t>(k)] = lim.lower[k] + f * (lim.upper[k] - lim.lower[k]);
  }
  return pose;
}

std::vector<TimingRun> timing_schedule(const core::MachineConfig& m, const TimingCollectOptions& o) {
  std::vector<TimingRun> runs;
  int id = 0;
  for (int j = 0; j < 3; ++j) {
    if (!o.joints[static_cast<std::size_t>(j)]) continue;
    const core::JointModel& jm = m.joint_model[static_cast<std::size_t>(j)];
    for (std::size_t p = 0; p < o.postures.size(); ++p) {
      // Steps from rest (dead time, lag, metering) at the first posture, both directions in turn
      // so that the joint comes back to where it started.
      if (p == 0)
        for (const double d : o.step_duties)
          for (const double sign : {1.0, -1.0}) {
            // Below the duty whose predicted speed the daemon refuses (max_speed, with the sweep
            // margin's 1.5 for a slow model): a step the limiter would scale measures nothing.
            double duty = d;
            auto w_max = [&](double x) {
              const double lo = m.limits.joints.lower[j], hi = m.limits.joints.upper[j];
              double w = 0.0;
              for (int k = 0; k <= 32; ++k) {
                const double v = std::abs(jm.velocity(lo + (hi - lo) * k / 32.0, x));
                if (std::isfinite(v)) w = std::max(w, v);
              }
              return w;
            };
            while (duty > 0.3 && w_max(sign * duty) > 0.95 * m.limits.max_speed_rad_s[j]) duty -= 0.05;
            TimingRun r;
            r.id = ++id;
            r.joint = j;
            r.posture = static_cast<int>(p);
            r.duty = sign * duty;
            r.step_s = o.step_s;
            runs.push_back(r);
          }
      // A staircase per direction through the file's dead zone of that direction (the joint fit's
      // rising edge): up from inside it to past it and back down to where it started.
      for (const double sign : {1.0, -1.0}) {
        const double dz = sign > 0 ? jm.positive.deadzone : jm.negative.deadzone;
        const double lo = std::max({dz - o.stair_below, dz * kMinDutyOfDeadzone + 0.005, 0.02});
        const double hi = std::min(dz + o.stair_above, 1.0);
        TimingRun r;
        r.id = ++id;
        r.joint = j;
        r.posture = static_cast<int>(p);
        r.duty = sign * lo;
        r.step_duty = o.stair_step_duty;
        r.step_s = o.stair_step_s;
        r.steps = std::clamp(static_cast<int>(std::floor((hi - lo) / o.stair_step_duty + 1e-9)), 1, 40);
        runs.push_back(r);
      }
    }
  }
  return runs;
}

namespace {

// One collect-timing procedure: the link, the options, the data gathered so far and the run being
// recorded. Its steps are the member functions, so collect() reads as the schedule; they share the
// samples, the run id they are marked with and the pause count, hence a class and not free
// functions.
class TimingCollect {
 public:
  TimingCollect(MachineLink& link, const core::MachineConfig& m, const TimingCollectOptions& o,
                const std::atomic<bool>* stop, const std::function<void(const std::string&)>& log)
      : link_(link),
        m_(m),
        o_(o),
        stop_(stop),
        log_(log),
        retry_{o.fault_wait_s, o.fault_clear_s, o.fault_retries, o.drive} {
    r_.data.label = "collect-timing (" + link.describe() + ")";
  }

  TimingCollectResult collect() {
    std::string why;
    if (!engage_joint_teleop(link_, why)) return finish(why);
    t_start_ = time_s(*link_.state());
    const std::vector<TimingRun> schedule = timing_schedule(m_, o_);
    for (std::size_t i = 0; i < schedule.size();) {
      // The runs of one joint at one posture share a start pose.
      std::size_t k = i;
      while (k < schedule.size() && schedule[k].joint == schedule[i].joint &&
             schedule[k].posture == schedule[i].posture)
        ++k;
      if (std::string w = run_group(schedule, i, k); !w.empty()) return finish(w);
      i = k;
    }
    r_.complete = true;
    return finish({});
  }

 private:
  void say(const std::string& line) const {
    if (log_) log_(line);
  }

  // The EXC_STATE messages of the last cycle as samples, marked with the run being recorded.
  void record() {
    for (const lcm::ArmStateSnapshot& s : link_.received()) {
      if (!r_.data.samples.empty() && time_s(s) <= r_.data.samples.back().t_s) continue;
      TimingSample smp;
      smp.t_s = time_s(s);
      smp.phi = s.phi;
      smp.duty = s.duty;
      smp.run = current_run_;
      smp.fault = s.fault_code != 0 || s.mode == kModeFault;
      r_.data.samples.push_back(smp);
    }
  }

  // The machine stopped and the result's figures: every way out of the procedure ends here.
  TimingCollectResult finish(std::string why) {
    r_.reason = std::move(why);
    stop_machine(link_);
    if (link_.state() && std::isfinite(t_start_)) r_.seconds = time_s(*link_.state()) - t_start_;
    const auto& s = r_.data.samples;
    for (std::size_t i = 1; i < s.size(); ++i)
      for (std::size_t j = 0; j < 3; ++j)
        if (s[i].duty[j] != 0.0) r_.motion_s[j] += s[i].t_s - s[i - 1].t_s;
    return r_;
  }

  // A run that did not finish cleanly leaves no rows marked with its id (resume runs it again).
  void forget_run() {
    for (std::size_t i = run_first_; i < r_.data.samples.size(); ++i) r_.data.samples[i].run = 0;
  }

  std::string retrying(const std::function<std::string()>& step) {
    return retry_through_faults(
        link_, m_, retry_, stop_, [this](const std::string& l) { say(l); }, r_.pauses, step);
  }

  [[nodiscard]] bool done(int id) const {
    return std::find(o_.done_runs.begin(), o_.done_runs.end(), id) != o_.done_runs.end();
  }

  // From rest: the previous run or the drive leaves the arm ringing for a while (the boom's
  // hydraulic mode), which would read as motion in the dead zone. Neutral until the joint has
  // been still for settle_still_s (its estimated speed), at most settle_max_s.
  std::string settle(const TimingRun& tr) {
    const double t0 = time_s(*link_.state());
    double still_since = t0;
    while (time_s(*link_.state()) - t0 < o_.settle_max_s &&
           time_s(*link_.state()) - still_since < o_.settle_still_s) {
      if (std::string stop_why = drive_step(link_, {0, 0, 0}, stop_); !stop_why.empty()) return stop_why;
      record();
      if (std::abs(link_.state()->omega[static_cast<std::size_t>(tr.joint)]) > o_.settle_rad_s)
        still_since = time_s(*link_.state());
    }
    return {};
  }

  // One run: "" when it ended as planned (or the daemon refused it: a note), else why to stop.
  std::string run(const TimingRun& tr) {
    const core::JointLimits& lim = m_.limits.joints;
    const auto j = static_cast<Eigen::Index>(tr.joint);
    const double peak = std::abs(tr.duty) + tr.steps * tr.step_duty;
    const double margin = sweep_margin_rad(m_, tr.joint, tr.duty > 0 ? peak : -peak, 0.02);
    const double theta_stop = tr.duty > 0 ? lim.upper[j] - margin : lim.lower[j] + margin;
    if (std::string stop_why = settle(tr); !stop_why.empty()) return stop_why;
    const double params[6] = {static_cast<double>(tr.joint), tr.duty, theta_stop, tr.step_duty, tr.step_s,
                              static_cast<double>(tr.steps)};
    current_run_ = tr.id;
    run_first_ = r_.data.samples.size();
    const std::int64_t seq = link_.send_task(kTaskCalibrationSweep, params);
    if (seq == 0) {
      current_run_ = 0;
      return "could not send the run " + tr.describe();
    }
    ++r_.runs;
    TaskRunWatch w;
    w.seq = seq;
    w.name = "the run " + tr.describe();
    w.label = tr.describe();
    w.timeout_s = (2.0 * tr.steps + 1.0) * tr.step_s + 10.0;
    w.after_s = o_.after_run_s;
    // A run that did not succeed leaves no rows marked with its id (resume runs it again); the stop
    // after it is recorded under its id all the same.
    std::string stop_why = watch_task_run(
        link_, w, stop_, [this] { record(); }, [this](const std::string& l) { say(l); },
        [&](const TaskStatus& ts) {
          if (ts.state == kStateSucceeded) return;
          r_.notes.push_back(tr.describe() + ": " + ts.message);
          forget_run();
        });
    if (!stop_why.empty()) {
      record();
      forget_run();
    }
    current_run_ = 0;
    return stop_why;
  }

  // The group's start pose, moved clear of the ground when --ground-z-m is given: the posture's
  // pose if the runs' travel (the joint +-0.3 rad about it) keeps the bucket clear, else the pose
  // that keeps it highest. "" or why the runs cannot be done.
  std::string start_pose(int joint, int posture, std::array<double, 3>& start) {
    const core::JointLimits& lim = m_.limits.joints;
    start = timing_start_pose(m_, joint, o_.postures[static_cast<std::size_t>(posture)]);
    if (!std::isfinite(o_.ground_z_m)) return {};
    auto clear = [&](std::array<double, 3> pose) {
      const auto j = static_cast<Eigen::Index>(joint);
      for (int step = -3; step <= 3; ++step) {
        core::JointVector t(pose[0], pose[1], pose[2]);
        t[j] = std::clamp(pose[static_cast<std::size_t>(joint)] + 0.1 * step, lim.lower[j], lim.upper[j]);
        const core::ArmPose p = core::forward_kinematics(m_.arm, t);
        if (std::min(p.bucket_tip_m.y(), p.stick_end_m.y()) < o_.ground_z_m + o_.ground_clearance_m)
          return false;
      }
      return true;
    };
    if (clear(start)) return {};
    const SweepRange sr = sweep_range_above_ground(m_, joint, o_.ground_z_m, o_.ground_clearance_m);
    std::array<double, 3> held = sr.hold_rad;
    held[static_cast<std::size_t>(joint)] = 0.5 * (sr.lo_rad + sr.hi_rad);
    if (!(sr.hi_rad > sr.lo_rad) || !clear(held))
      return std::string("the ") + kJointNames[joint] +
             " timing runs cannot keep the bucket above the ground (--ground-z-m): no pose of the "
             "other joints keeps it clear";
    say(std::string(kJointNames[joint]) + " posture " + std::to_string(posture + 1) +
        ": would bring the bucket near the ground; the pose that keeps it highest instead");
    start = held;
    return {};
  }

  // The runs schedule[i, k) of one joint at one posture: to their start pose, then each run from
  // it (runs in the resumed data skipped). "" or why to stop.
  std::string run_group(const std::vector<TimingRun>& schedule, std::size_t i, std::size_t k) {
    const bool all_done = std::all_of(schedule.begin() + static_cast<std::ptrdiff_t>(i),
                                      schedule.begin() + static_cast<std::ptrdiff_t>(k),
                                      [&](const TimingRun& t) { return done(t.id); });
    const int joint = schedule[i].joint;
    const int posture = schedule[i].posture;
    if (all_done) {
      say(std::string(kJointNames[joint]) + " posture " + std::to_string(posture + 1) +
          ": every run in the resumed data, skipped");
      return {};
    }
    std::array<double, 3> start{};
    if (std::string w = start_pose(joint, posture, start); !w.empty()) return w;
    say(std::string(kJointNames[joint]) + " posture " + std::to_string(posture + 1) + ": to " +
        format_theta_deg(start));
    if (std::string w = retrying([&] { return drive_to(link_, m_, start, o_.drive, stop_); }); !w.empty())
      return "to the start of the " + std::string(kJointNames[joint]) + " timing runs: " + w;
    for (; i < k; ++i) {
      const TimingRun& tr = schedule[i];
      if (done(tr.id)) {
        say(tr.describe() + ": in the resumed data, skipped");
        continue;
      }
      // Every run starts from the posture (the steps and staircases move the joint a little).
      const std::array<double, 3> here = link_.state()->theta;
      if (std::abs(here[static_cast<std::size_t>(joint)] - start[static_cast<std::size_t>(joint)]) > 0.15)
        if (std::string w = retrying([&] { return drive_to(link_, m_, start, o_.drive, stop_); }); !w.empty())
          return w;
      if (std::string w = retrying([&] { return run(tr); }); !w.empty()) return w;
    }
    return {};
  }

  MachineLink& link_;
  const core::MachineConfig& m_;
  const TimingCollectOptions& o_;
  const std::atomic<bool>* stop_;
  const std::function<void(const std::string&)>& log_;
  const FaultRetry retry_;
  TimingCollectResult r_;
  double t_start_ = std::numeric_limits<double>::quiet_NaN();
  int current_run_ = 0;
  std::size_t run_first_ = 0;  // the current run's first sample (dropped when it fails)
};

}  // namespace

TimingCollectResult collect_timing(MachineLink& link, const core::MachineConfig& m,
                                   const TimingCollectOptions& o, const std::atomic<bool>* stop,
                                   const std::function<void(const std::string&)>& log) {
  return TimingCollect(link, m, o, stop, log).collect();
}

}  // namespace exc::calib
