// Valve-controlled cylinders of the plant, per valve:
//   PWM duty -> pilot (solenoid hysteresis, play) -> spring dead zone -> main spool (dead time,
//   first-order lag) -> meter-in flow through a load-sensing pressure compensator and meter-out
//   orifice to tank -> chamber pressure dynamics -> cylinder force (minus seal friction).
// One pump is shared: its pressure follows the highest load + the LS margin (capped by relief),
// its flow is limited by displacement and engine power, and when the valves ask for more than it
// gives, every valve gets the same fraction (flow sharing).
//
// Orifice: Q = K a(x) sqrt(dp), linear below 2 bar. Chambers (docs/PLANT.md):
//   dp_A/dt = beta(p_A) / (V_A0 + A_A (L - L_min)) (Q_A - A_A Ldot - C_leak (p_A - p_B)), likewise B.
// The damping terms (values and sources: docs/PLANT.md): beta(p) of aerated oil (soft
// at low pressure), turbulent line losses in series with every valve orifice, laminar leakage
// across the overlapped lands of a centred spool (P -> A/B, A/B -> T), an A -> B regeneration
// check valve on retract where fitted, and seal friction with a Stribeck breakaway, a Coulomb
// level that grows with the sealed pressure and a smooth (tanh) zero crossing.
// The valve block's port valves, on every work port: a make-up (anti-cavitation) check from the
// return line that opens once the chamber falls its cracking pressure below tank pressure, a port
// (secondary) relief to tank that cracks a few per cent above the main relief, and the small seat
// leakage of the two. Relieved and made-up oil go to / come from tank: nothing is created or lost
// by clamping (a 0 Pa floor stays only as the vapour-pressure limit of the gauge scale).
// Hose walls are viscoelastic: a share of each chamber's compliance follows its pressure with a
// relaxation time (a standard linear solid), which takes energy out of the arm's ringing on its
// oil springs after a stop and leaves the static stiffness as it was. The pump's pressure rises
// toward load + margin as a first-order lag (swash-plate upstroke from standby) and falls at once.
// Pressures are integrated with a linearly implicit Euler step per chamber, so small chamber
// volumes near the stroke ends stay stable at the MuJoCo step.
//
// Units: SI; duty is a fraction in [-1, 1] with the sign of the daemon's convention (positive
// raises theta of arm_model.hpp); spool position is in [-1, 1] with + = cylinder extending.
// Real-time: no allocation after construction, noexcept stepping.
#pragma once

#include <array>
#include <cstdint>

#include "exc/sim/linkage.hpp"
#include "exc/sim/plant_config.hpp"

namespace exc::sim {

/// Everything one valve-cylinder pair exposes to tests and the truth output.
struct ValveCylinderState {
  double duty = 0.0;          ///< commanded duty [-1, 1] (theta sign)
  double pilot = 0.0;         ///< duty after the solenoid hysteresis [-1, 1] (theta sign)
  double spool_target = 0.0;  ///< spool position the pilot asks for, + = extend [-1, 1]
  double spool = 0.0;         ///< actual spool position after dead time and lag [-1, 1]
  double p_a_pa = 0.0;        ///< bore-side pressure [Pa]
  double p_b_pa = 0.0;        ///< rod-side pressure [Pa]
  double q_in_m3_s = 0.0;     ///< meter-in flow delivered (after flow sharing) [m^3/s]
  double force_n = 0.0;       ///< rod force, + pushes the cylinder longer [N]
  /// The pressure the hose walls' delayed compliance is in equilibrium with, per chamber [Pa]
  /// (it follows p_a / p_b with the hose relaxation time).
  double p_wall_a_pa = 0.0;
  double p_wall_b_pa = 0.0;
};

class Hydraulics {
 public:
  /// `extend_sign_theta` comes from compute_stroke_limits: maps the duty sign onto the spool.
  Hydraulics(const PlantConfig& config, const JointRanges& ranges);

  /// Sets chamber pressures that hold `static_force_n` at rest (low side at 2 MPa) and clears the
  /// spool and pilot history.
  void reset(const std::array<double, kJoints>& length_m,
             const std::array<double, kJoints>& static_force_n) noexcept;

  /// The duty the PLC applies to each valve [-1, 1] (clamped; non-finite counts as 0).
  void set_duty(const std::array<double, kJoints>& duty) noexcept;

  /// Advances by dt (one mechanics step) given the cylinder lengths and rates at the start of the
  /// step; updates the forces that act during the next step.
  void step(double dt_s, const std::array<double, kJoints>& length_m,
            const std::array<double, kJoints>& velocity_m_s) noexcept;

  [[nodiscard]] const ValveCylinderState& state(int joint) const noexcept { return st_[joint]; }
  [[nodiscard]] double force(int joint) const noexcept { return st_[joint].force_n; }
  [[nodiscard]] double pump_pressure_pa() const noexcept { return p_pump_; }
  [[nodiscard]] double pump_flow_m3_s() const noexcept { return q_pump_; }
  /// Fraction of the demanded flow the pump delivered in the last step (1 = not saturated).
  [[nodiscard]] double flow_share() const noexcept { return share_; }
  [[nodiscard]] double area_a_m2(int joint) const noexcept { return area_a_[joint]; }
  [[nodiscard]] double area_b_m2(int joint) const noexcept { return area_b_[joint]; }

 private:
  static constexpr int kDelaySlots = 1024;

  /// What a mechanics step holds over its pressure substeps, per valve-cylinder pair.
  struct HeldTerms {
    double a = 0.0;      // valve opening a(x)
    bool open = false;   // a > 1e-6
    double r_in = 0.0;   // line resistance on the meter-in side
    double qmax = 0.0;   // rated meter-in flow in the present direction
    double scale = 0.0;  // qmax a / sqrt(margin)
    double k_out = 0.0;  // meter-out orifice with its line
    double k_reg = 0.0;  // regeneration check with its lines (retract only)
    double c1a = 0.0, c1b = 0.0, c1a_tw = 0.0, c1b_tw = 0.0;  // hose walls' delayed compliance
    double ka = 0.0, kb = 0.0;                                // chambers' instantaneous stiffness
  };
  /// One substep's compensated meter-in demand per valve and its slope d q / d p_in (<= 0).
  struct Demand {
    std::array<double, kJoints> q{};
    std::array<double, kJoints> dq_dp{};
  };

  // The stages of step(), in its order. Separate because each has its own physics (pilot and
  // spool; the terms held over the substeps; the shared pump; each chamber's implicit pressure
  // step; seal friction) and the step reads as that sequence.
  void step_spools(double dt_s) noexcept;
  [[nodiscard]] std::array<HeldTerms, kJoints> hold_terms(
      const std::array<double, kJoints>& length_m) const noexcept;
  void step_pump(double h, const std::array<HeldTerms, kJoints>& held, Demand& demand) noexcept;
  void step_chambers(double h, const std::array<HeldTerms, kJoints>& held, const Demand& demand,
                     const std::array<double, kJoints>& velocity_m_s) noexcept;
  void update_forces(const std::array<double, kJoints>& velocity_m_s) noexcept;

  const PlantConfig& cfg_;  // owned by the caller (Plant), outlives this object
  std::array<int, kJoints> extend_sign_{};
  std::array<double, kJoints> area_a_{};
  std::array<double, kJoints> area_b_{};
  std::array<double, kJoints> k_out_ext_{};   // meter-out orifice coefficient from B when extending
  std::array<double, kJoints> k_out_ret_{};   // from A when retracting
  std::array<double, kJoints> r_line_a_{};    // turbulent line resistance of the A line [Pa/(m^3/s)^2]
  std::array<double, kJoints> r_line_b_{};    // same, B line
  std::array<double, kJoints> k_makeup_a_{};  // open make-up check, tank -> A, linear [m^3/(s Pa)]
  std::array<double, kJoints> k_makeup_b_{};  // same, tank -> B
  std::array<double, kJoints> k_relief_a_{};  // open port relief, A -> tank, linear [m^3/(s Pa)]
  std::array<double, kJoints> k_relief_b_{};  // same, B -> tank
  std::array<ValveCylinderState, kJoints> st_{};
  std::array<std::array<double, kDelaySlots>, kJoints> delay_{};
  int delay_head_ = 0;
  double p_pump_ = 0.0;
  double q_pump_ = 0.0;
  double share_ = 1.0;
};

}  // namespace exc::sim
