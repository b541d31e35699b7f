// The dig and grade task controller (the paper's Section V-D): plays a planned task — a short
// list of joint trajectories, one per phase (approach, penetrate, drag, curl, lift out, dump; or
// approach, lower, grade, lift) — with Eq. (13)'s law on each, and keeps the operator in the loop.
//
// Law, per joint:  omega' = r * omega_d(tau) + clamp(kp e + clamp(ki integral(e)))     (Eq. 13)
// with e = theta_d(tau) - theta (the integral holds the tip against soil loads and gravity)
// with tau the plan's own clock, advanced by r * dt. The rate r in [0, 1] is the time warp that
// makes the reference wait for the arm instead of running away from it (soil resistance, the pump
// shared with other joints, the limits stage slowing near a fence): r falls from 1 to 0 as the
// largest tracking error goes from warp_start to warp_stop path tolerances, and rises back when
// the arm has caught up. The error is the larger of the joint errors (in path_tolerance_rad) and
// the tip's distance from its reference (in tip_tolerance_m): a few hundredths of a radian at the
// boom are decimetres at the tip. The same rate, ramped at rate_ramp_per_s, decelerates the arm ON its path
// for a pause or a cancel (and accelerates it again on resume): no jump in the demand.
// In a dig (a plan with an early exit) a joint's lag counts only beyond its hold_band_rad (the
// feedback hardly closes an error inside it across the valves' dead zone), and in the curl only
// the bucket's lag counts (the soil pushes the standing boom and stick off their references).
//
// Stall (dig only, phases marked stall_watch: penetrate, drag): when the soil holds the bucket —
// the joints move at less than stall_speed_fraction of the demand while the demand is high, or the
// warp stays below stall_rate — for stall_time_s, the rest of the cut is skipped: the bucket curls
// where it is, then a joint-space bridge goes to the plan's early-exit pose (the carry pose) and
// the plan resumes at resume_segment (the dump). A second stall, or any phase that cannot follow
// its path for stuck_time_s, aborts with kToleranceViolated and the reason.
//
// Settle (a segment's settle_tip_m > 0; the grade's lower): at the segment's end the reference
// stands at its last point and every joint's PI pulls the arm onto it (the hold band does not
// apply: the point is to close the error the band would leave), until the estimated tip is within
// settle_tip_m of the reference's tip with the arm at rest; bounded by settle_time_s, after which
// the next segment starts anyway and its phase is published as "grade (entry not settled in time)".
//
// Statuses: kOk "<phase>" / "<phase>: settling" / "paused" / "cancelling: decelerating"; kFinished "task
// done" / "cancelled: at rest"; kToleranceViolated "stalled: ..." ; kRefused "no task plan" / the loader's.
// Plans are built by exc_planning (the daemon plans them off this controller, before the mode is
// entered): this controller knows no Cartesian geometry. load() copies into fixed storage;
// activate() and update() neither allocate, lock nor throw. Not thread-safe.
// Units: rad, rad/s, s.
#pragma once

#include <array>
#include <cstdint>

#include "exc/control/controller.hpp"
#include "exc/control/joint_trajectory_controller.hpp"
#include "exc/core/arm_model.hpp"

namespace exc::core {
struct MachineConfig;
}

namespace exc::control {

/// Phases of a task (values stable: published in EXC_TASK_STATUS's text and exc-bench traces).
enum class TaskPhase : std::uint8_t {
  kNone = 0,
  kApproach = 1,    ///< to above the excavation point / the grade's start
  kPenetrate = 2,   ///< the cutting edge into the soil
  kDrag = 3,        ///< along the cut at depth, towards the cab
  kCurl = 4,        ///< bucket curled in: the cut closes
  kLiftOut = 5,     ///< out of the ground and over the dump point
  kDump = 6,        ///< bucket curled out over the dump point
  kLower = 7,       ///< grade: down to the start of the design line
  kGrade = 8,       ///< grade: tip along the design line, bucket locked
  kLiftOff = 9,     ///< grade: off the finished surface
  kEarlyExit = 10,  ///< dig: the stall's bridge (curl where stuck, to the carry pose)
  kCount = 11,
};

[[nodiscard]] const char* to_string(TaskPhase p) noexcept;

struct TaskSegment {
  TaskPhase phase = TaskPhase::kNone;
  bool stall_watch = false;  ///< the soil may stall the bucket here: skip to the early exit
  /// Settle at this segment's end (0: none): the reference stands at its last point, with the
  /// position feedback on every joint (no hold band), until the estimated tip is within this of the
  /// reference's tip and the arm is at rest, or settle_time_s has passed [m].
  double settle_tip_m = 0.0;
  double settle_time_s = 0.0;  ///< the settle's bound [s]; past it the next segment starts anyway
  JointTrajectory trajectory;
};

/// A planned task: segments played in order, each starting where the previous ends.
struct TaskPlan {
  static constexpr int kMaxSegments = 8;
  std::array<TaskSegment, kMaxSegments> segments{};
  int count = 0;
  int resume_segment = -1;  ///< after a stall's early exit, continue here (-1: finish instead)
  core::JointVector early_exit_theta = core::JointVector::Zero();  ///< the bridge's goal [rad]
  double curl_bucket_angle_rad = 0.0;  ///< Theta the bridge curls the bucket to first [rad]

  /// Appends a segment (copied); false when full or the trajectory is empty.
  bool push(TaskPhase phase, bool stall_watch, const JointTrajectory& t) noexcept;
  [[nodiscard]] double duration_s() const noexcept;
};

/// nullptr when p is playable (1..kMaxSegments valid segments, resume index in range), else why.
[[nodiscard]] const char* validate(const TaskPlan& p) noexcept;

struct TaskControllerSettings {
  Eigen::Vector3d kp_per_s{2.5, 2.5, 2.5};               ///< position feedback [1/s]
  Eigen::Vector3d ki_per_s2{1.5, 1.5, 1.5};              ///< its integral (soil loads, gravity) [1/s^2]
  Eigen::Vector3d integral_rad_s{0.15, 0.15, 0.2};       ///< |integral term| clamp [rad/s]
  Eigen::Vector3d correction_rad_s{0.3, 0.3, 0.5};       ///< |feedback| clamp [rad/s]
  Eigen::Vector3d path_tolerance_rad{0.10, 0.10, 0.15};  ///< the warp's unit in joint space [rad]
  /// A joint whose reference stands (the boom through a dump) is held with closed valves while its
  /// error is inside this band [rad]: position feedback across the valves' dead zone would open
  /// them at their smallest flow, overshoot and reverse (a ~1 Hz hunt of the loaded boom).
  Eigen::Vector3d hold_band_rad{0.03, 0.03, 0.04};
  double tip_tolerance_m = 0.12;  ///< and at the bucket tip (reference vs estimate, Eq. 2) [m]
  Eigen::Vector3d goal_tolerance_rad{0.03, 0.03, 0.05};  ///< end of the last segment [rad]
  double goal_time_s = 1.5;                              ///< after the end, at most this long converging [s]
  double warp_start = 0.5;               ///< error [path tolerances] where the reference starts waiting
  double warp_stop = 1.0;                ///< error where it stands still
  double rate_ramp_per_s = 2.0;          ///< pause / resume / cancel ramp of the rate [1/s] (0.5 s to rest)
  double stall_speed_fraction = 0.3;     ///< joints slower than this fraction of the demand ...
  double stall_min_demand_rad_s = 0.12;  ///< ... while the demand (boom, stick norm) is above this
  double stall_rate = 0.3;               ///< or the warp below this ...
  double stall_time_s = 0.6;             ///< ... this long: stalled [s]
  double stuck_time_s = 4.0;             ///< a phase not following its path this long aborts [s]
  double bridge_speed_rad_s = 0.5;       ///< the early exit's joint speeds [rad/s]
  double bridge_accel_rad_s2 = 1.0;      ///< its accelerations [rad/s^2]
  double rest_speed_rad_s = 0.03;        ///< |omega| below this counts as at rest [rad/s]
  core::JointLimits joints;              ///< soft joint limits: the bridge's curl stays inside [rad]
  double limit_margin_rad = 0.05;        ///< by this much [rad] (ModeManager fills joints from its limits)
};

[[nodiscard]] const char* validate(const TaskControllerSettings& s) noexcept;

/// The dig/grade controller's settings from a loaded machine file: gains.task (Eq. 13's PI per
/// joint); the rest keeps its defaults (ModeManager fills the joint limits). Start-up only.
[[nodiscard]] TaskControllerSettings task_settings_from(const core::MachineConfig& m) noexcept;

class DigGradeController final : public Controller {
 public:
  explicit DigGradeController(const core::ArmParameters& arm = {},
                              const TaskControllerSettings& s = {}) noexcept;

  /// Loads the plan for the next activation (copied, allocation-free). nullptr when accepted.
  const char* load(const TaskPlan& plan) noexcept;
  /// Pause (true) or resume (false): the rate ramps to 0 / back to 1 on the path.
  void set_paused(bool paused) noexcept { paused_ = paused; }

  void activate(const core::EstimatedState& estimate, std::int64_t time_ns) noexcept override;
  [[nodiscard]] ControlOutput update(const ControlInput& in) noexcept override;
  [[nodiscard]] const char* name() const noexcept override { return "dig/grade task"; }

  [[nodiscard]] TaskPhase phase() const noexcept;
  [[nodiscard]] int segment() const noexcept { return seg_; }
  [[nodiscard]] bool paused() const noexcept { return paused_; }
  [[nodiscard]] double rate() const noexcept { return rate_; }
  [[nodiscard]] int stalls() const noexcept { return stalls_; }
  /// The phase the last stall of this activation happened in (kPenetrate or kDrag); kNone when
  /// none did. A stall in the drag came after the penetration reached the layer's depth.
  [[nodiscard]] TaskPhase stall_phase() const noexcept { return stall_phase_; }
  /// True while the reference stands at a settling segment's end.
  [[nodiscard]] bool settling() const noexcept { return state_ == State::kSettling; }
  /// Settles of this task that ended on their time bound (not on the tolerance).
  [[nodiscard]] int settle_timeouts() const noexcept { return settle_timeouts_; }
  [[nodiscard]] const core::JointVector& reference() const noexcept { return theta_d_; }
  [[nodiscard]] const TaskPlan& plan() const noexcept { return plan_; }

 private:
  // The task's states and their transitions (each made in the one function named):
  //   kEmpty --load--> kLoaded --activate--> kRunning (or kFailed: refused)
  //   kRunning --advance: segment end--> kRunning (next) | kSettling (settle_tip_m > 0)
  //                                      | kConverging (the last segment)
  //   kRunning --stalled: the soil holds the bucket--> kBridge (first stall) | kFailed
  //   kRunning, kBridge --stalled: stuck_time_s--> kFailed
  //   kBridge --advance: bridge end--> kRunning at resume_segment
  //   kSettling --settle: on the reference or settle_time_s--> kRunning (next segment)
  //   kConverging --converge: in goal tolerance or goal_time_s--> kDone
  //   any running state --stop_for_operator: cancelled and at rest--> kDone
  enum class State : std::uint8_t {
    kEmpty,
    kLoaded,
    kRunning,
    kBridge,
    kSettling,
    kConverging,
    kDone,
    kFailed
  };
  /// One cycle's reference and tracking error (Eq. 13's inputs).
  struct Tracking {
    core::JointVector theta_d = core::JointVector::Zero();  ///< reference at tau [rad]
    Eigen::Vector3d omega_d = Eigen::Vector3d::Zero();      ///< its planned speed [rad/s]
    Eigen::Vector3d err = Eigen::Vector3d::Zero();          ///< theta_d - theta [rad]
    std::array<bool, 3> holding{};  ///< joints held with closed valves (inside the hold band)
    double warp_error = 0.0;        ///< the warp's error [path / tip tolerances]
  };
  ControlOutput hold(ControllerStatus s, const char* reason) noexcept;
  bool build_bridge(const core::JointVector& theta) noexcept;
  [[nodiscard]] const JointTrajectory& current() const noexcept;
  // The steps of update(), in their order.
  [[nodiscard]] Tracking track(const JointTrajectory& traj, const core::EstimatedState& est) const noexcept;
  void ramp_rate(double warp_error, double dt) noexcept;
  ControlOutput feedback(const Tracking& t, double dt) noexcept;
  ControlOutput stop_for_operator(ControlOutput out, const core::EstimatedState& est) noexcept;
  ControlOutput converge(ControlOutput out, const Tracking& t, double dt) noexcept;
  ControlOutput settle(ControlOutput out, const Tracking& t, const core::EstimatedState& est,
                       double dt) noexcept;
  /// True when this cycle ends in a stall's transition (out then holds what to return).
  bool stalled(ControlOutput& out, const core::EstimatedState& est, double dt) noexcept;
  void advance(const JointTrajectory& traj, double dt) noexcept;
  /// Into kDone or kFailed: the hold's status and reason from now on.
  ControlOutput finish(ControllerStatus s, const char* reason, State end) noexcept;

  core::ArmParameters arm_;
  TaskControllerSettings s_;
  bool settings_ok_ = false;
  TaskPlan plan_;
  JointTrajectory bridge_;
  State state_ = State::kEmpty;
  int seg_ = 0;
  TaskPhase stall_phase_ = TaskPhase::kNone;
  double tau_s_ = 0.0;
  double rate_ = 0.0;
  double stall_s_ = 0.0;
  double stuck_s_ = 0.0;
  double converge_s_ = 0.0;
  double settle_s_ = 0.0;
  int stalls_ = 0;
  int settle_timeouts_ = 0;
  bool unsettled_ = false;  // the current segment began after a settle timed out
  bool paused_ = false;
  bool cancelled_ = false;
  core::JointVector theta_d_ = core::JointVector::Zero();
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();  // ki * integral of e, clamped [rad/s]
  ControllerStatus hold_status_ = ControllerStatus::kIdle;
  const char* hold_reason_ = "no task plan";
};

}  // namespace exc::control
