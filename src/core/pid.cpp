#include "exc/core/pid.hpp"

#include <algorithm>
#include <cmath>

namespace exc::core {
namespace {

bool finite_nonneg(double x) noexcept {
  return std::isfinite(x) && x >= 0.0;
}

PidGains zero_gains() noexcept {
  PidGains g;
  g.kp = g.ki = g.kd = 0.0;
  return g;
}

// Sign of the push the error gives the output: saturated high and still pushing up (or low and
// pushing down) is the windup case.
bool pushes_into_saturation(double u_unsat, double lo, double hi, double push) noexcept {
  return (u_unsat > hi && push > 0.0) || (u_unsat < lo && push < 0.0);
}

}  // namespace

const char* to_string(AntiWindup a) noexcept {
  switch (a) {
    case AntiWindup::kNone:
      return "none";
    case AntiWindup::kConditionalIntegration:
      return "conditional integration";
    case AntiWindup::kBackCalculation:
      return "back-calculation";
  }
  return "unknown";
}

const char* validate(const PidGains& g) noexcept {
  if (!finite_nonneg(g.kp)) return "pid: kp must be finite and >= 0";
  if (!finite_nonneg(g.ki)) return "pid: ki must be finite and >= 0";
  if (!finite_nonneg(g.kd)) return "pid: kd must be finite and >= 0";
  if (!std::isfinite(g.output_min) || !std::isfinite(g.output_max) || !(g.output_min < g.output_max)) {
    return "pid: output_min and output_max must be finite with output_min < output_max";
  }
  if (!finite_nonneg(g.tracking_gain)) return "pid: tracking_gain must be finite and >= 0";
  if (g.anti_windup != AntiWindup::kNone && g.anti_windup != AntiWindup::kConditionalIntegration &&
      g.anti_windup != AntiWindup::kBackCalculation) {
    return "pid: anti_windup is not a known strategy";
  }
  return nullptr;
}

// ---- positional -------------------------------------------------------------------------------

Pid::Pid(const PidGains& g) noexcept : g_(validate(g) == nullptr ? g : zero_gains()) {}

bool Pid::set_gains(const PidGains& g) noexcept {
  if (validate(g) != nullptr) return false;
  g_ = g;
  return true;
}

void Pid::reset() noexcept {
  i_ = 0.0;
  e_prev_ = 0.0;
  have_prev_ = false;
  u_ = 0.0;
  ok_ = true;
}

double Pid::update(double error, double dt_s) noexcept {
  ok_ = std::isfinite(error) && std::isfinite(dt_s) && dt_s > 0.0;
  if (!ok_) return u_;
  const double p = g_.kp * error;
  const double d = have_prev_ ? g_.kd * (error - e_prev_) / dt_s : 0.0;
  const double i_step = g_.ki * error * dt_s;

  double i = i_ + i_step;
  double u_unsat = p + i + d;
  switch (g_.anti_windup) {
    case AntiWindup::kNone:
      break;
    case AntiWindup::kConditionalIntegration:
      // Integrate only when that does not drive a saturated output further.
      if (pushes_into_saturation(u_unsat, g_.output_min, g_.output_max, error)) {
        i = i_;
        u_unsat = p + i + d;
      }
      break;
    case AntiWindup::kBackCalculation: {
      const double kb = g_.tracking_gain > 0.0 ? g_.tracking_gain : g_.kp > 0.0 ? g_.ki / g_.kp : 1.0 / dt_s;
      const double u_sat = std::clamp(u_unsat, g_.output_min, g_.output_max);
      // The integrator is driven back by the amount the output is clamped (Astrom & Hagglund).
      i += kb * (u_sat - u_unsat) * dt_s;
      break;
    }
  }
  i_ = i;
  e_prev_ = error;
  have_prev_ = true;
  u_ = std::clamp(u_unsat, g_.output_min, g_.output_max);
  return u_;
}

// ---- incremental (Eq. 11) ---------------------------------------------------------------------

IncrementalPid::IncrementalPid(const PidGains& g) noexcept : g_(validate(g) == nullptr ? g : zero_gains()) {}

bool IncrementalPid::set_gains(const PidGains& g) noexcept {
  if (validate(g) != nullptr) return false;
  g_ = g;
  return true;
}

void IncrementalPid::reset() noexcept {
  reset_to(0.0);
}

void IncrementalPid::reset_to(double u) noexcept {
  u_ = std::isfinite(u) ? std::clamp(u, g_.output_min, g_.output_max) : 0.0;
  acc_ = u_;
  e1_ = e2_ = 0.0;
  history_ = 0;
  ok_ = true;
}

double IncrementalPid::update(double error, double dt_s) noexcept {
  ok_ = std::isfinite(error) && std::isfinite(dt_s) && dt_s > 0.0;
  if (!ok_) return u_;
  // Missing history repeats the current error: no proportional or derivative kick at start.
  const double e1 = history_ >= 1 ? e1_ : error;
  const double e2 = history_ >= 2 ? e2_ : e1;
  const double dp = g_.kp * (error - e1);
  const double di = g_.ki * error * dt_s;
  const double dd = g_.kd * (error - 2.0 * e1 + e2) / dt_s;

  double acc = acc_ + dp + di + dd;  // Eq. (11): p_pid is the running sum of the increments
  switch (g_.anti_windup) {
    case AntiWindup::kNone:
      break;
    case AntiWindup::kConditionalIntegration:
      // The integral step is dropped only while the output already sits at the limit it would
      // push further into; a step that crosses the limit is clamped to it. Dropping a crossing
      // step instead left the output up to one step short of the limit for good (the FF-PID's
      // "closed valve" bound, u = -omega_d / |omega_m|, then stayed at the dead zone's edge).
      if ((acc_ >= g_.output_max && error > 0.0) || (acc_ <= g_.output_min && error < 0.0)) acc -= di;
      acc = std::clamp(acc, g_.output_min, g_.output_max);
      break;
    case AntiWindup::kBackCalculation:
      acc = std::clamp(acc, g_.output_min, g_.output_max);
      break;
  }
  acc_ = acc;
  e2_ = e1;
  e1_ = error;
  history_ = std::min(history_ + 1, 2);
  u_ = std::clamp(acc_, g_.output_min, g_.output_max);
  return u_;
}

}  // namespace exc::core
