#include "exc/sim/hydraulics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace exc::sim {
namespace {

constexpr double kLinearBelowPa = 2e5;  // orifices are laminar (linear) below ~2 bar
constexpr double kRestLowPressurePa = 2e6;
constexpr double kCompensatorDroop = 0.10;  // flow loss at relief pressure, fraction
constexpr double kAtmospherePa = 1.0e5;
constexpr double kAirPolytropic = 1.4;  // bubbles compress adiabatically at the arm's 1-5 Hz

// Effective bulk modulus of aerated oil at gauge pressure p (Merritt 1967 Sec. 2.3; Gholizadeh,
// Burton & Schoenau 2011): the air volume fraction shrinks as (p_atm / p_abs)^(1/n) and its
// compliance x / (n p_abs) adds to that of oil and hoses.
double bulk_modulus(double beta_high, double air_fraction, double p) {
  if (air_fraction <= 0.0) return beta_high;
  const double pa = std::max(p, 0.0) + kAtmospherePa;
  const double x = air_fraction * std::pow(kAtmospherePa / pa, 1.0 / kAirPolytropic);
  return 1.0 / (1.0 / beta_high + x / (kAirPolytropic * pa));
}

// An orifice of coefficient k (flow per sqrt(Pa)) in series with a turbulent line of resistance r
// (dp = r Q^2): the pressure drops add, so 1/k_eff^2 = 1/k^2 + r.
double with_line(double k, double r) {
  return k <= 0.0 ? 0.0 : 1.0 / std::sqrt(1.0 / (k * k) + r);
}

// sqrt(dp) with a linear laminar region; `slope` gets d/d(dp).
double orifice(double dp, double& slope) {
  if (dp <= 0.0) {
    slope = 0.0;
    return 0.0;
  }
  if (dp < kLinearBelowPa) {
    slope = 1.0 / std::sqrt(kLinearBelowPa);
    return dp * slope;
  }
  const double s = std::sqrt(dp);
  slope = 0.5 / s;
  return s;
}

// Play operator: the output follows the input only once the input leaves a band of `width`.
double play(double out, double in, double width) {
  const double h = 0.5 * width;
  if (in > out + h) return in - h;
  if (in < out - h) return in + h;
  return out;
}

}  // namespace

Hydraulics::Hydraulics(const PlantConfig& config, const JointRanges& ranges) : cfg_(config) {
  for (int j = 0; j < kJoints; ++j) {
    const CylinderConfig& c = cfg_.cylinders[j];
    const ValveConfig& v = cfg_.valves[j];
    extend_sign_[j] = ranges.extend_sign_theta[j];
    area_a_[j] = c.count * std::numbers::pi * 0.25 * c.bore_m * c.bore_m;
    area_b_[j] = c.count * std::numbers::pi * 0.25 * (c.bore_m * c.bore_m - c.rod_m * c.rod_m);
    // Sized so that at full opening and full meter-in flow the return side drops the
    // configured pressure: the return flow is the meter-in flow times the area ratio.
    k_out_ext_[j] = v.flow_extend_m3_s * (area_b_[j] / area_a_[j]) / std::sqrt(v.meter_out_dp_extend_pa);
    k_out_ret_[j] = v.flow_retract_m3_s * (area_a_[j] / area_b_[j]) / std::sqrt(v.meter_out_dp_retract_pa);
    // Each line is sized for the largest flow it carries; line_loss is the drop at that flow.
    const double q_a = std::max(v.flow_extend_m3_s, v.flow_retract_m3_s * area_a_[j] / area_b_[j]);
    const double q_b = std::max(v.flow_retract_m3_s, v.flow_extend_m3_s * area_b_[j] / area_a_[j]);
    r_line_a_[j] = cfg_.hydraulics.line_loss_pa / (q_a * q_a);
    r_line_b_[j] = cfg_.hydraulics.line_loss_pa / (q_b * q_b);
    // The port valves are sized for the largest flow their port carries (as the lines): the
    // make-up check passes it at makeup_dp beyond cracking, the port relief at its override.
    const HydraulicConfig& hc = cfg_.hydraulics;
    const double p_crack = hc.relief_pressure_pa * hc.port_relief_ratio;
    k_makeup_a_[j] = q_a / hc.makeup_dp_pa;
    k_makeup_b_[j] = q_b / hc.makeup_dp_pa;
    k_relief_a_[j] = q_a / (hc.port_relief_override * p_crack);
    k_relief_b_[j] = q_b / (hc.port_relief_override * p_crack);
  }
  p_pump_ = cfg_.hydraulics.standby_pressure_pa;
}

void Hydraulics::reset(const std::array<double, kJoints>& length_m,
                       const std::array<double, kJoints>& static_force_n) noexcept {
  (void)length_m;
  for (int j = 0; j < kJoints; ++j) {
    ValveCylinderState& s = st_[j];
    s = ValveCylinderState{};
    const double f = static_force_n[j];
    if (f >= 0.0) {
      s.p_b_pa = kRestLowPressurePa;
      s.p_a_pa = (f + s.p_b_pa * area_b_[j]) / area_a_[j];
    } else {
      s.p_a_pa = kRestLowPressurePa;
      s.p_b_pa = (s.p_a_pa * area_a_[j] - f) / area_b_[j];
    }
    const double relief = cfg_.hydraulics.relief_pressure_pa;
    s.p_a_pa = std::clamp(s.p_a_pa, 0.0, relief);
    s.p_b_pa = std::clamp(s.p_b_pa, 0.0, relief);
    s.force_n = s.p_a_pa * area_a_[j] - s.p_b_pa * area_b_[j];
    s.p_wall_a_pa = s.p_a_pa;
    s.p_wall_b_pa = s.p_b_pa;
    delay_[j].fill(0.0);
  }
  delay_head_ = 0;
  p_pump_ = cfg_.hydraulics.standby_pressure_pa;
  q_pump_ = 0.0;
  share_ = 1.0;
}

void Hydraulics::set_duty(const std::array<double, kJoints>& duty) noexcept {
  for (int j = 0; j < kJoints; ++j)
    st_[j].duty = std::isfinite(duty[j]) ? std::clamp(duty[j], -1.0, 1.0) : 0.0;
}

void Hydraulics::step(double dt_s, const std::array<double, kJoints>& length_m,
                      const std::array<double, kJoints>& velocity_m_s) noexcept {
  step_spools(dt_s);
  // The aerated bulk modulus is taken once per mechanics step (a pow per chamber): over 1 ms the
  // pressure moves it by a few per cent at most, except through cavitation, where it is tiny anyway.
  const int n = std::max(cfg_.hydraulic_substeps, 1);
  const double h = dt_s / n;
  const std::array<HeldTerms, kJoints> held = hold_terms(length_m);
  for (int sub = 0; sub < n; ++sub) {
    Demand demand;
    step_pump(h, held, demand);
    step_chambers(h, held, demand, velocity_m_s);
  }
  update_forces(velocity_m_s);
}

// The stages below are step()'s own code, split for reading; forced inline because as calls they
// cost 0.3 k instructions a step (the unsplit step 5.55 k; inlined 5.62 k).
[[gnu::always_inline]] inline void Hydraulics::step_spools(double dt_s) noexcept {
  // Pilot stage and spool, once per mechanics step (the substeps hold them).
  delay_head_ = (delay_head_ + 1) % kDelaySlots;
  for (int j = 0; j < kJoints; ++j) {
    const ValveConfig& v = cfg_.valves[j];
    ValveCylinderState& s = st_[j];
    s.pilot = play(s.pilot, s.duty, v.hysteresis);
    // The pilot spring preload: nothing moves until the pilot passes the dead zone, then the
    // spool opens proportionally over the rest of the range.
    const double mag = std::abs(s.pilot);
    const double dz = s.pilot >= 0.0 ? v.deadzone_pos : v.deadzone_neg;
    const double open = mag > dz ? std::min((mag - dz) / (1.0 - dz), 1.0) : 0.0;
    s.spool_target = (s.pilot >= 0.0 ? 1.0 : -1.0) * extend_sign_[j] * open;
    delay_[j][delay_head_] = s.spool_target;
    const int lag_steps = std::clamp(static_cast<int>(std::lround(v.dead_time_s / dt_s)), 0, kDelaySlots - 1);
    const double delayed = delay_[j][(delay_head_ - lag_steps + kDelaySlots) % kDelaySlots];
    s.spool += (delayed - s.spool) * std::min(dt_s / v.spool_tau_s, 1.0);
  }
}

[[gnu::always_inline]] inline std::array<Hydraulics::HeldTerms, kJoints> Hydraulics::hold_terms(
    const std::array<double, kJoints>& length_m) const noexcept {
  // Everything that depends only on the spool, the cylinder length and the bulk modulus (all held
  // over the substeps) is evaluated here once, with exactly the expressions the substeps used, so
  // the substeps compute the same numbers with a fraction of the pow, sqrt and divide calls.
  const HydraulicConfig& hc = cfg_.hydraulics;
  const double tw = hc.hose_relaxation_s;
  const double sqrt_margin = std::sqrt(hc.ls_margin_pa);
  std::array<HeldTerms, kJoints> held{};
  for (int j = 0; j < kJoints; ++j) {
    const ValveCylinderState& s = st_[j];
    const CylinderConfig& c = cfg_.cylinders[j];
    const ValveConfig& v = cfg_.valves[j];
    HeldTerms& k = held[j];
    k.a = std::pow(std::abs(s.spool), v.opening_exponent);
    k.open = k.a > 1e-6;
    k.r_in = s.spool > 0.0 ? r_line_a_[j] : r_line_b_[j];
    k.qmax = s.spool > 0.0 ? v.flow_extend_m3_s : v.flow_retract_m3_s;
    k.scale = k.qmax * k.a / sqrt_margin;
    if (s.spool > 0.0 && k.open) {
      k.k_out = with_line(k_out_ext_[j] * k.a, r_line_b_[j]);
    } else if (s.spool < 0.0 && k.open) {
      k.k_out = with_line(k_out_ret_[j] * k.a, r_line_a_[j]);
      if (v.regeneration > 0.0)
        k.k_reg = with_line(v.regeneration * k_out_ret_[j] * k.a, r_line_a_[j] + r_line_b_[j]);
    }
    const double len = std::clamp(length_m[j], c.length_min_m, c.length_max_m);
    const double va = c.dead_volume_m3 + area_a_[j] * (len - c.length_min_m);
    const double vb = c.dead_volume_m3 + area_b_[j] * (c.length_max_m - len);
    k.c1a = hc.hose_viscoelastic_fraction * va / hc.bulk_modulus_pa;
    k.c1b = hc.hose_viscoelastic_fraction * vb / hc.bulk_modulus_pa;
    k.c1a_tw = k.c1a / tw;
    k.c1b_tw = k.c1b / tw;
    // beta(p) <= beta_high and the fraction <= 0.5, so the instantaneous compliance stays >= half.
    const double beta_a = bulk_modulus(hc.bulk_modulus_pa, hc.air_fraction, s.p_a_pa);
    const double beta_b = bulk_modulus(hc.bulk_modulus_pa, hc.air_fraction, s.p_b_pa);
    k.ka = 1.0 / (va / beta_a - k.c1a);
    k.kb = 1.0 / (vb / beta_b - k.c1b);
  }
  return held;
}

[[gnu::always_inline]] inline void Hydraulics::step_pump(double h, const std::array<HeldTerms, kJoints>& held,
                                                         Demand& demand) noexcept {
  const HydraulicConfig& hc = cfg_.hydraulics;
  // Pump pressure follows the highest meter-in chamber pressure plus the LS margin.
  double p_ls = 0.0;
  bool any = false;
  for (int j = 0; j < kJoints; ++j) {
    const ValveCylinderState& s = st_[j];
    if (held[j].open) {
      any = true;
      // The LS signal is the work-port pressure at the valve: the cylinder's plus the line drop.
      const double r = held[j].r_in;
      p_ls = std::max(p_ls, (s.spool > 0.0 ? s.p_a_pa : s.p_b_pa) + r * s.q_in_m3_s * s.q_in_m3_s);
    }
  }
  // The pump cannot jump from standby to a high load pressure: its swash plate upstrokes and its
  // line fills (a first-order lag, pump_response_s). That is also what lets a trapped chamber
  // vent through its meter-out notch before the other side is driven to the relief. It falls at
  // once: destroking and the LS line's drain to tank are much faster.
  const double p_target =
      any ? std::min(std::max(p_ls + hc.ls_margin_pa, hc.standby_pressure_pa), hc.relief_pressure_pa)
          : hc.standby_pressure_pa;
  if (hc.pump_response_s > 0.0 && p_target > p_pump_)
    p_pump_ += (p_target - p_pump_) * std::min(h / hc.pump_response_s, 1.0);
  else
    p_pump_ = p_target;

  // Compensated meter-in demand: the compensator holds the margin across the spool, so the
  // flow depends on the opening only, until the pump cannot keep the margin.
  double q_sum = 0.0;
  for (int j = 0; j < kJoints; ++j) {
    const ValveCylinderState& s = st_[j];
    const HeldTerms& k = held[j];
    if (k.a <= 1e-6) continue;
    const double r = k.r_in;
    const double p_in = s.spool > 0.0 ? s.p_a_pa : s.p_b_pa;
    const double dp = std::min(p_pump_ - p_in - r * s.q_in_m3_s * s.q_in_m3_s, hc.ls_margin_pa);
    double slope = 0.0;
    const double root = orifice(dp, slope);
    const double scale = k.scale;
    // A real compensator droops: its flow falls slightly with load pressure. That flow-pressure
    // coefficient is also what damps the hydraulic resonance of the arm.
    const double droop = 1.0 - kCompensatorDroop * std::clamp(p_in / hc.relief_pressure_pa, 0.0, 1.0);
    demand.q[j] = scale * root * droop;
    demand.dq_dp[j] = (p_pump_ - p_in < hc.ls_margin_pa ? -scale * slope * droop : 0.0) -
                      scale * root * kCompensatorDroop / hc.relief_pressure_pa;
    q_sum += demand.q[j];
  }
  const double q_avail =
      std::min(hc.pump_flow_max_m3_s, hc.pump_efficiency * hc.pump_power_w / std::max(p_pump_, 1e6));
  share_ = q_sum > q_avail ? q_avail / q_sum : 1.0;
  q_pump_ = std::min(q_sum, q_avail);
}

[[gnu::always_inline]] inline void Hydraulics::step_chambers(
    double h, const std::array<HeldTerms, kJoints>& held, const Demand& demand,
    const std::array<double, kJoints>& velocity_m_s) noexcept {
  const HydraulicConfig& hc = cfg_.hydraulics;
  const double tw = hc.hose_relaxation_s;
  const double h_tw = h / tw;
  const double p_makeup = hc.tank_pressure_pa - hc.makeup_cracking_pa;
  const double p_port = hc.relief_pressure_pa * hc.port_relief_ratio;
  for (int j = 0; j < kJoints; ++j) {
    ValveCylinderState& s = st_[j];
    const CylinderConfig& c = cfg_.cylinders[j];
    const ValveConfig& v = cfg_.valves[j];
    const HeldTerms& k = held[j];
    const double aa = area_a_[j], ab = area_b_[j];
    const double vel = velocity_m_s[j];
    const double leak = c.leakage_m3_s_pa * (s.p_a_pa - s.p_b_pa);

    // Net flow into each chamber f(p) and its derivative df/dp (for the implicit step).
    double fa = -aa * vel - leak, dfa = -c.leakage_m3_s_pa;
    double fb = ab * vel + leak, dfb = -c.leakage_m3_s_pa;
    const double q_in = demand.q[j] * share_;
    const double dq_in = demand.dq_dp[j] * share_;
    double slope = 0.0;
    if (s.spool > 0.0 && k.open) {  // P -> A, B -> T
      fa += q_in, dfa += dq_in;
      const double q_out = k.k_out * orifice(s.p_b_pa - hc.tank_pressure_pa, slope);
      fb -= q_out, dfb -= k.k_out * slope;
    } else if (s.spool < 0.0 && k.open) {  // P -> B, A -> T
      fb += q_in, dfb += dq_in;
      const double q_out = k.k_out * orifice(s.p_a_pa - hc.tank_pressure_pa, slope);
      fa -= q_out, dfa -= k.k_out * slope;
      if (v.regeneration > 0.0) {
        // Regeneration check valve A -> B: opens only while the bore side is the higher.
        const double q_r = k.k_reg * orifice(s.p_a_pa - s.p_b_pa, slope);
        fa -= q_r, dfa -= k.k_reg * slope;
        fb += q_r;
      }
    }
    // Laminar leakage across the overlapped lands (always there; it matters when centred):
    // each port to tank, and from the pump into a port below pump pressure (load-check valves
    // keep a loaded port from leaking back into the pump line).
    const double cl = v.centre_leakage_m3_s_pa;
    fa -= cl * (s.p_a_pa - hc.tank_pressure_pa), dfa -= cl;
    fb -= cl * (s.p_b_pa - hc.tank_pressure_pa), dfb -= cl;
    if (p_pump_ > s.p_a_pa) fa += cl * (p_pump_ - s.p_a_pa), dfa -= cl;
    if (p_pump_ > s.p_b_pa) fb += cl * (p_pump_ - s.p_b_pa), dfb -= cl;
    // The port valves. Make-up check: tank -> chamber once the chamber is makeup_cracking below
    // tank (linear beyond cracking: a poppet whose opening grows with the pressure difference).
    // Port relief: chamber -> tank above its cracking pressure, linear over its override.
    // Seat leakage of both: laminar, chamber -> tank. All enter the implicit step with their
    // slopes, so a wide-open valve on a small chamber stays stable.
    const double cs = hc.port_valve_leakage_m3_s_pa;
    fa -= cs * (s.p_a_pa - hc.tank_pressure_pa), dfa -= cs;
    fb -= cs * (s.p_b_pa - hc.tank_pressure_pa), dfb -= cs;
    if (s.p_a_pa < p_makeup) fa += k_makeup_a_[j] * (p_makeup - s.p_a_pa), dfa -= k_makeup_a_[j];
    if (s.p_b_pa < p_makeup) fb += k_makeup_b_[j] * (p_makeup - s.p_b_pa), dfb -= k_makeup_b_[j];
    if (s.p_a_pa > p_port) fa -= k_relief_a_[j] * (s.p_a_pa - p_port), dfa -= k_relief_a_[j];
    if (s.p_b_pa > p_port) fb -= k_relief_b_[j] * (s.p_b_pa - p_port), dfb -= k_relief_b_[j];
    s.q_in_m3_s = q_in;
    // Hose walls (standard linear solid): the delayed compliance c1 = fraction x V / beta_high
    // takes the flow c1 (p - p_wall) / tau while p_wall relaxes toward p; the instantaneous rest,
    // V / beta(p) - c1, sets how fast p moves. Statically the chamber is as stiff as before.
    fa -= k.c1a * (s.p_a_pa - s.p_wall_a_pa) / tw, dfa -= k.c1a_tw;
    fb -= k.c1b * (s.p_b_pa - s.p_wall_b_pa) / tw, dfb -= k.c1b_tw;
    const double ka = k.ka, kb = k.kb;
    // Linearly implicit Euler: p' = p + h k f / (1 - h k df/dp), df/dp <= 0.
    s.p_a_pa += h * ka * fa / (1.0 - h * ka * std::min(dfa, 0.0));
    s.p_b_pa += h * kb * fb / (1.0 - h * kb * std::min(dfb, 0.0));
    // Absolute zero of the oil's vapour pressure on the gauge scale; with the make-up checks a
    // chamber gets there only if its port valves are configured shut.
    s.p_a_pa = std::max(s.p_a_pa, 0.0);
    s.p_b_pa = std::max(s.p_b_pa, 0.0);
    // The walls relax toward the new pressure (implicit: stable for any h / tau).
    s.p_wall_a_pa = (s.p_wall_a_pa + h_tw * s.p_a_pa) / (1.0 + h_tw);
    s.p_wall_b_pa = (s.p_wall_b_pa + h_tw * s.p_b_pa) / (1.0 + h_tw);
  }
}

inline void Hydraulics::update_forces(const std::array<double, kJoints>& velocity_m_s) noexcept {
  for (int j = 0; j < kJoints; ++j) {
    const CylinderConfig& c = cfg_.cylinders[j];
    ValveCylinderState& s = st_[j];
    const double v = velocity_m_s[j];
    // Seal friction (Jelali & Kroll 2003 Sec. 3.4; Tran, Hafizah & Yanada 2012): Stribeck curve
    // with a pressure-dependent Coulomb level, tanh zero crossing so the force is smooth in v.
    const double seal_m = std::numbers::pi * c.count *
                          (std::abs(s.p_a_pa - s.p_b_pa) * c.bore_m + std::max(s.p_b_pa, 0.0) * c.rod_m);
    const double f_c = c.coulomb_friction_n + c.seal_pressure_friction_m * seal_m;
    const double vs = v / c.stribeck_velocity_m_s;
    const double f_level = f_c * (1.0 + (c.stribeck_ratio - 1.0) * std::exp(-vs * vs));
    const double friction = f_level * std::tanh(v / c.friction_smoothing_m_s) + c.viscous_friction_ns_m * v;
    s.force_n = s.p_a_pa * area_a_[j] - s.p_b_pa * area_b_[j] - friction;
  }
}

}  // namespace exc::sim
