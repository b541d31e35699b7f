#include "exc/planning/plan_worker.hpp"

#include <chrono>

#include "exc/core/realtime.hpp"

namespace exc::planning {

void run_plan_job(Planner& planner, const DigSettings& dig, const GradeSettings& grade, const PlanJob& job,
                  PlanOutcome& out) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  out.ticket = job.ticket;
  out.bucket_rad = std::nan("");
  out.planned_on = std::this_thread::get_id();
  if (job.kind == PlanJob::Kind::kGrade) {
    double bucket = 0.0;
    out.result = plan_grade(planner, job.grade, grade, job.theta_now, out.plan, bucket);
    out.bucket_rad = bucket;
  } else {
    out.dig = job.dig;
    out.result = plan_dig_cycle(planner, job.dig, dig, job.cycle, job.theta_now, out.plan);
    if (!out.result.ok() && job.has_fallback) {
      out.dig = job.fallback;
      out.result = plan_dig_cycle(planner, job.fallback, dig, job.cycle, job.theta_now, out.plan);
    }
  }
  out.planning_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
}

PlanWorker::PlanWorker(const Planner& planner, const DigSettings& dig, const GradeSettings& grade)
    : planner_(planner), dig_(dig), grade_(grade), thread_([this] { run(); }) {}

PlanWorker::~PlanWorker() {
  stop_.store(true, std::memory_order_release);
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
  thread_.join();
}

bool PlanWorker::post(const PlanJob& job) noexcept {
  if (state_.load(std::memory_order_acquire) != kIdle) return false;
  job_ = job;  // the slot is the loop's while the state is kIdle
  state_.store(kPosted, std::memory_order_release);
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
  return true;
}

const PlanOutcome* PlanWorker::ready() const noexcept {
  return state_.load(std::memory_order_acquire) == kDone ? &outcome_ : nullptr;
}

void PlanWorker::release() noexcept {
  std::uint32_t done = kDone;
  (void)state_.compare_exchange_strong(done, kIdle, std::memory_order_acq_rel);
}

void PlanWorker::wait() const noexcept {
  while (state_.load(std::memory_order_acquire) == kPosted) state_.wait(kPosted, std::memory_order_acquire);
}

bool PlanWorker::idle() const noexcept {
  return state_.load(std::memory_order_acquire) == kIdle;
}

void PlanWorker::run() noexcept {
  // A process started real-time (systemd's CPUSchedulingPolicy) passes its policy on to every
  // thread it creates: planning must never compete with the loop for the CPU.
  (void)core::demote_to_normal_scheduling();
  std::uint32_t seen = 0;
  for (;;) {
    wake_.wait(seen, std::memory_order_acquire);
    seen = wake_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    if (state_.load(std::memory_order_acquire) != kPosted) continue;
    run_plan_job(planner_, dig_, grade_, job_, outcome_);
    state_.store(kDone, std::memory_order_release);
    state_.notify_all();  // a lock-step wait()
  }
}

}  // namespace exc::planning
