// PID controllers with a named anti-windup strategy, in positional and incremental (velocity)
// form. The incremental form is the one of Eq. (11): p_pid = sum_t delta_pid(e_t), so the
// controller keeps its output u and adds one increment per cycle; Eq. (12) adds the feedforward
// p_f outside of it (u is the PID part only).
//
// Positional form, error e_k, step dt:
//   P = kp e_k,  D = kd (e_k - e_{k-1}) / dt (0 on the first update after reset),
//   I_k = I_{k-1} + ki e_k dt (subject to anti-windup),  u_k = clamp(P + I_k + D, min, max).
// Incremental form:
//   du_k = kp (e_k - e_{k-1}) + ki e_k dt + kd (e_k - 2 e_{k-1} + e_{k-2}) / dt, where missing
//   history counts as e_{k-1} = e_k (no derivative / proportional kick on the first update),
//   u_k = clamp(u_{k-1} + du_k, min, max) (subject to anti-windup).
//
// Anti-windup strategies (AntiWindup):
//   kNone                    — positional: the integral grows without bound while the output is
//                              clamped; incremental: the accumulator u* grows unclamped and the
//                              output is clamp(u*) (shows windup: a reason to pick another).
//   kConditionalIntegration  — positional: the integral is frozen in a cycle where the output is
//                              saturated and the error would drive it further (clamping);
//                              incremental: the ki term of du is dropped while the output already
//                              sits at the limit the error pushes towards; a step that crosses a
//                              limit is clamped to it (so the output reaches its limit exactly).
//   kBackCalculation         — positional: the integral is corrected by
//                              kb (u_sat - u_unsat) dt each cycle (tracking gain kb [1/s]; 0 means
//                              the common choice kb = ki / kp, or 1/dt without kp);
//                              incremental: the accumulator is set back to the clamped output, the
//                              velocity form's back-calculation with kb = 1/dt.
//
// Units follow the loop using it (e.g. error rad/s -> duty fraction for Eq. 11). update() is
// noexcept, allocation-free and lock-free: safe in the 100 Hz loop. A non-finite error or
// dt <= 0 changes nothing and returns the previous output (and update_ok() is false).
#pragma once

#include <cstdint>

namespace exc::core {

enum class AntiWindup : std::uint8_t { kNone = 0, kConditionalIntegration = 1, kBackCalculation = 2 };

[[nodiscard]] const char* to_string(AntiWindup a) noexcept;

struct PidGains {
  double kp = 0.0;           ///< proportional gain [output / error]
  double ki = 0.0;           ///< integral gain [output / (error s)]
  double kd = 0.0;           ///< derivative gain [output s / error]
  double output_min = -1.0;  ///< lower output clamp
  double output_max = 1.0;   ///< upper output clamp
  AntiWindup anti_windup = AntiWindup::kConditionalIntegration;
  double tracking_gain = 0.0;  ///< kb of back-calculation [1/s]; 0: ki / kp (positional form)
};

/// nullptr when g is usable, otherwise a static message naming the bad field
/// (gains finite and >= 0, output_min < output_max, tracking_gain finite and >= 0).
[[nodiscard]] const char* validate(const PidGains& g) noexcept;

/// Positional PID.
class Pid {
 public:
  /// Gains that fail validate() are replaced by all-zero gains (output 0); check set_gains().
  explicit Pid(const PidGains& g = {}) noexcept;

  /// Replaces the gains (state kept); false and nothing changed when validate(g) fails.
  [[nodiscard]] bool set_gains(const PidGains& g) noexcept;
  [[nodiscard]] const PidGains& gains() const noexcept { return g_; }

  /// One step with error = setpoint - measurement and the time since the last step [s].
  [[nodiscard]] double update(double error, double dt_s) noexcept;
  void reset() noexcept;  ///< integral, history and output to zero

  [[nodiscard]] double output() const noexcept { return u_; }
  [[nodiscard]] double integral() const noexcept { return i_; }  ///< integral term I_k [output units]
  [[nodiscard]] bool update_ok() const noexcept { return ok_; }  ///< the last update used its inputs

 private:
  PidGains g_;
  double i_ = 0.0;
  double e_prev_ = 0.0;
  bool have_prev_ = false;
  double u_ = 0.0;
  bool ok_ = true;
};

/// Incremental (velocity-form) PID of Eq. (11).
class IncrementalPid {
 public:
  explicit IncrementalPid(const PidGains& g = {}) noexcept;

  [[nodiscard]] bool set_gains(const PidGains& g) noexcept;
  [[nodiscard]] const PidGains& gains() const noexcept { return g_; }

  /// One step with error = setpoint - measurement and the time since the last step [s].
  [[nodiscard]] double update(double error, double dt_s) noexcept;
  void reset() noexcept;  ///< accumulator, history and output to zero
  /// Starts the accumulator at u (clamped), e.g. for a bumpless switch into this controller.
  void reset_to(double u) noexcept;

  [[nodiscard]] double output() const noexcept { return u_; }
  [[nodiscard]] double accumulator() const noexcept { return acc_; }  ///< u* before the output clamp
  [[nodiscard]] bool update_ok() const noexcept { return ok_; }

 private:
  PidGains g_;
  double acc_ = 0.0;
  double e1_ = 0.0;  // e_{k-1}
  double e2_ = 0.0;  // e_{k-2}
  int history_ = 0;  // how many past errors are known (0..2)
  double u_ = 0.0;
  bool ok_ = true;
};

}  // namespace exc::core
