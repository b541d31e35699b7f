// The planning worker: the dig and grade planners (tasks.hpp) on a thread of their own, so that
// the 100 Hz loop carries nothing but its cycle. A plan's IK searches and time scaling take
// milliseconds (docs/PLANNING.md "Where planning runs"); on the loop thread they would stretch the
// cycle that accepts a task, or ends a dig cycle, by that much.
//
// The hand-off is one preallocated slot of each kind, owned in turn by the loop and the worker
// through one atomic state (a single-producer / single-consumer mailbox):
//   kIdle    the loop may write a job                     (loop: post)
//   kPosted  the worker owns the job slot and will plan   (worker)
//   kDone    the outcome slot is the loop's to read       (loop: ready / release -> kIdle)
// The loop never blocks, locks, allocates or throws on post(), ready() or release(); posting
// wakes the worker through a futex (std::atomic::notify_one: a system call that never waits).
// wait() is the exception, for lock-step runs only (tests, exc-bench): it blocks the calling
// thread until the job in flight is planned, so that simulated time stands still while the
// worker plans and the run stays bit-for-bit what planning inline gave.
//
// One job at a time: post() refuses while a job is in flight or an outcome unread. Each job
// carries a ticket the loop chooses; an outcome whose ticket is stale (its task was cancelled
// meanwhile) is released unread.
//
// Thread safety: post / ready / release / wait / idle from one thread (the loop) only; the worker
// thread is the object's own. The constructor starts the thread and the destructor joins it
// (start-up and shutdown: they allocate). The worker runs at normal priority (SCHED_OTHER) even
// when the process was started real-time. Units as tasks.hpp: m, rad; planning time in ns of
// std::chrono::steady_clock.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <thread>

#include "exc/control/dig_grade_controller.hpp"
#include "exc/planning/planner.hpp"
#include "exc/planning/tasks.hpp"

namespace exc::planning {

/// What to plan. Trivially copyable, fixed size.
struct PlanJob {
  enum class Kind : std::uint8_t {
    kDigCycle,  ///< plan_dig_cycle(dig, cycle); on failure the fallback, when there is one
    kGrade,     ///< plan_grade(grade)
  };
  Kind kind = Kind::kDigCycle;
  std::uint64_t ticket = 0;                                 ///< the loop's, returned in the outcome
  core::JointVector theta_now = core::JointVector::Zero();  ///< the arm when the job was posted [rad]
  DigRequest dig{};
  int cycle = 0;  ///< 0-based dig cycle
  /// A re-plan after a stalled drag: when `dig` cannot be planned, `fallback` is (the stalled
  /// layer again, thinner: TaskRunner's rule).
  bool has_fallback = false;
  DigRequest fallback{};
  GradeRequest grade{};
};

/// What came of it.
struct PlanOutcome {
  std::uint64_t ticket = 0;
  PlanResult result{};
  control::TaskPlan plan{};
  DigRequest dig{};                  ///< the request `plan` is of (the fallback when that was used)
  double bucket_rad = std::nan("");  ///< a grade's locked Theta [rad]
  std::int64_t planning_ns = 0;      ///< the planner's wall time, steady clock [ns]
  std::thread::id planned_on{};      ///< the thread that planned (tests: never the loop's)
};

/// Plans `job` into `out` on the calling thread (what the worker runs). Allocation-free.
void run_plan_job(Planner& planner, const DigSettings& dig, const GradeSettings& grade, const PlanJob& job,
                  PlanOutcome& out) noexcept;

class PlanWorker {
 public:
  /// Copies the planner and settings and starts the worker thread (start-up only: allocates).
  PlanWorker(const Planner& planner, const DigSettings& dig, const GradeSettings& grade);
  ~PlanWorker();
  PlanWorker(const PlanWorker&) = delete;
  PlanWorker& operator=(const PlanWorker&) = delete;

  /// Loop thread: hands `job` to the worker. false (nothing posted) while another job is in flight
  /// or its outcome is unread. Real-time safe.
  bool post(const PlanJob& job) noexcept;
  /// Loop thread: the outcome once the worker is done, else nullptr. Valid until release().
  /// Real-time safe, never waits.
  [[nodiscard]] const PlanOutcome* ready() const noexcept;
  /// Loop thread: done with ready()'s outcome; the worker may take the next job.
  void release() noexcept;
  /// Loop thread, lock-step runs only: blocks until the job in flight is planned (returns at once
  /// when none is). Not real-time safe by design: see the file comment.
  void wait() const noexcept;
  /// No job in flight and no outcome unread.
  [[nodiscard]] bool idle() const noexcept;
  [[nodiscard]] std::thread::id thread_id() const noexcept { return thread_.get_id(); }

 private:
  enum : std::uint32_t { kIdle = 0, kPosted = 1, kDone = 2 };
  void run() noexcept;

  Planner planner_;
  DigSettings dig_;
  GradeSettings grade_;
  PlanJob job_{};
  PlanOutcome outcome_{};
  std::atomic<std::uint32_t> state_{kIdle};
  std::atomic<std::uint32_t> wake_{0};  // bumped on every post and on stop: the worker waits on it
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started once everything above exists
};

}  // namespace exc::planning
