#include "exc/core/joint_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace exc::core {

double Polynomial::operator()(double x) const noexcept {
  double y = 0.0;
  for (int i = degree; i >= 0; --i) y = y * x + c[static_cast<std::size_t>(i)];  // Horner
  return y;
}

double Polynomial::derivative(double x) const noexcept {
  double y = 0.0;
  for (int i = degree; i >= 1; --i) y = y * x + i * c[static_cast<std::size_t>(i)];
  return y;
}

namespace {

// v_n below the dead zone is zero by definition, and a fitted polynomial may dip below zero near
// its root, so clamp: a valve never drives its cylinder backwards.
double normalised_speed(const JointDirectionModel& d, double abs_duty) noexcept {
  if (abs_duty < d.deadzone) return 0.0;
  return std::max(0.0, d.v_n(std::min(abs_duty, 1.0)));
}

// v_n^-1 on [deadzone, 1]: the smallest duty whose v_n reaches v, p(v) = min{p : v_n(p) >= v}.
// Defined that way the inverse is non-decreasing in v for any v_n, even a fit that wiggles (a
// bisection on a non-monotone v_n could jump back and forth): the first of 64 cells of
// [deadzone, 1] whose right end reaches v is found by a scan, then bisected. A dip of v_n narrower
// than one cell (1/64 of the range) is not seen; the machine file's rules refuse a v_n that
// decreases at those 64 points anyway. Bounded time (65 + 48 evaluations), no allocation.
constexpr int kCells = VnInverseTable::kCells;

double grid_point(double lo0, int k) noexcept {
  return k == kCells ? 1.0 : lo0 + (1.0 - lo0) / kCells * k;
}

double invert_vn_search(const JointDirectionModel& d, double v) noexcept {
  const double lo0 = d.deadzone;
  if (v <= normalised_speed(d, lo0)) return lo0;
  double lo = lo0;
  double hi = -1.0;
  for (int k = 1; k <= kCells; ++k) {
    const double p = grid_point(lo0, k);
    if (normalised_speed(d, p) >= v) {
      hi = p;
      break;
    }
    lo = p;
  }
  if (hi < 0.0) return 1.0;  // beyond the valve's reach: saturate
  // normalised_speed(lo) < v <= normalised_speed(hi): bisect for the crossing inside the cell.
  for (int i = 0; i < 48; ++i) {
    const double mid = 0.5 * (lo + hi);
    (normalised_speed(d, mid) < v ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

bool table_is_current(const JointDirectionModel& d) noexcept {
  const VnInverseTable& t = d.inverse;
  if (!t.rising || t.for_deadzone != d.deadzone || t.for_v_n.degree != d.v_n.degree) return false;
  for (int i = 0; i <= d.v_n.degree; ++i) {
    if (t.for_v_n.c[static_cast<std::size_t>(i)] != d.v_n.c[static_cast<std::size_t>(i)]) return false;
  }
  return true;
}

// v_n and its slope at x in one Horner pass.
void value_and_slope(const Polynomial& p, double x, double& value, double& slope) noexcept {
  double y = 0.0;
  double dy = 0.0;
  for (int i = p.degree; i >= 0; --i) {
    dy = dy * x + y;
    y = y * x + p.c[static_cast<std::size_t>(i)];
  }
  value = y;
  slope = dy;
}

// The same p(v) from the table: the first grid value reaching v by a binary search (the grid
// values never fall: table_is_current requires v_n' > 0), then the crossing inside that cell by
// Newton's method kept inside the cell's bracket (a bisection step whenever Newton would leave
// it). v_n rises through the cell, so the crossing is unique and both searches find it; they
// agree to a few ulps. 6 table reads and typically 3-4 evaluations instead of 113.
double invert_vn_table(const JointDirectionModel& d, double v) noexcept {
  const std::array<double, kCells + 1>& t = d.inverse.v;
  if (v <= t[0]) return d.deadzone;
  if (v > t[kCells]) return 1.0;  // beyond the valve's reach: saturate
  int a = 0;                      // t[a] < v <= t[b]
  int b = kCells;
  while (b - a > 1) {
    const int m = (a + b) / 2;
    (t[static_cast<std::size_t>(m)] < v ? a : b) = m;
  }
  double lo = grid_point(d.deadzone, a);
  double hi = grid_point(d.deadzone, b);
  const double t_lo = t[static_cast<std::size_t>(a)];
  const double t_hi = t[static_cast<std::size_t>(b)];
  double x = lo + (hi - lo) * (v - t_lo) / (t_hi - t_lo);  // the chord's crossing
  for (int i = 0; i < 64; ++i) {
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    double y = 0.0;
    double slope = 0.0;
    value_and_slope(d.v_n, x, y, slope);
    y = std::max(0.0, y);  // normalised_speed's clamp (x is inside [deadzone, 1])
    (y < v ? lo : hi) = x;
    if (hi - lo <= 4.0 * std::numeric_limits<double>::epsilon() * hi) break;
    const double next = slope > 0.0 ? x - (y - v) / slope : 0.5 * (lo + hi);
    if (std::abs(next - x) <= 2.0 * std::numeric_limits<double>::epsilon() * x) {
      x = next;
      break;
    }
    x = next;
  }
  return std::clamp(x, lo, hi);
}

double invert_vn(const JointDirectionModel& d, double v) noexcept {
  if (!(v > 0.0)) return 0.0;
  return table_is_current(d) ? invert_vn_table(d, v) : invert_vn_search(d, v);
}

void prepare(JointDirectionModel& d) noexcept {
  VnInverseTable& t = d.inverse;
  t = VnInverseTable{};
  bool rising = std::isfinite(d.deadzone) && d.deadzone >= 0.0 && d.deadzone < 1.0;
  for (int k = 0; k <= kCells && rising; ++k) {
    t.v[static_cast<std::size_t>(k)] = normalised_speed(d, grid_point(d.deadzone, k));
    if (!std::isfinite(t.v[static_cast<std::size_t>(k)])) rising = false;
  }
  // Rising everywhere: v_n' > 0 at 8 points a cell and the grid values strictly increasing, with
  // v_n > 0 past the dead zone's edge (where normalised_speed's clamp would flatten it).
  for (int k = 1; k <= kCells && rising; ++k) {
    if (!(t.v[static_cast<std::size_t>(k)] > t.v[static_cast<std::size_t>(k - 1)])) rising = false;
    const double a = grid_point(d.deadzone, k - 1);
    const double b = grid_point(d.deadzone, k);
    for (int s = 0; s <= 8 && rising; ++s) {
      const double x = a + (b - a) * s / 8.0;
      if (!(d.v_n.derivative(x) > 0.0) || (k > 1 && !(d.v_n(x) > 0.0))) rising = false;
    }
  }
  t.rising = rising;
  t.for_v_n = d.v_n;
  t.for_deadzone = d.deadzone;
}
}  // namespace

double JointModel::omega_m(double theta_rad, double sign) const noexcept {
  const double t = std::clamp(theta_rad, theta_min_rad, theta_max_rad);
  return sign >= 0.0 ? positive.omega_m(t) : negative.omega_m(t);
}

double JointModel::velocity(double theta_rad, double duty) const noexcept {
  if (duty == 0.0 || !std::isfinite(duty)) return 0.0;
  const JointDirectionModel& d = duty > 0.0 ? positive : negative;
  return omega_m(theta_rad, duty) * normalised_speed(d, std::abs(duty));  // Eq. (9)
}

double JointModel::feedforward_duty(double theta_rad, double omega_desired) const noexcept {
  if (omega_desired == 0.0 || !std::isfinite(omega_desired) || !std::isfinite(theta_rad)) return 0.0;
  const double sign = omega_desired > 0.0 ? 1.0 : -1.0;
  const double wm = omega_m(theta_rad, sign);
  // omega_m must point the way of the demand; a fit that says otherwise is outside its data.
  if (!(wm * sign > 1e-6)) return 0.0;
  const JointDirectionModel& d = sign > 0.0 ? positive : negative;
  return sign * invert_vn(d, omega_desired / wm);  // Eq. (10)
}

void JointModel::prepare_inverse() noexcept {
  prepare(positive);
  prepare(negative);
}

double JointModel::duty_for_normalised_speed(double v_normalised) const noexcept {
  if (v_normalised == 0.0 || !std::isfinite(v_normalised)) return 0.0;
  const double sign = v_normalised > 0.0 ? 1.0 : -1.0;
  return sign * invert_vn(sign > 0.0 ? positive : negative, std::abs(v_normalised));
}

JointModel nominal_joint_model(double omega_pos_rad_s, double omega_neg_rad_s, double deadzone,
                               double p_ref) noexcept {
  JointModel m;
  m.p_ref = p_ref;
  for (JointDirectionModel* d : {&m.positive, &m.negative}) {
    d->deadzone = deadzone;
    d->v_n.degree = 1;
    d->v_n.c[1] = 1.0 / (p_ref - deadzone);
    d->v_n.c[0] = -deadzone / (p_ref - deadzone);
  }
  m.positive.omega_m.degree = 0;
  m.positive.omega_m.c[0] = std::abs(omega_pos_rad_s);
  m.negative.omega_m.degree = 0;
  m.negative.omega_m.c[0] = -std::abs(omega_neg_rad_s);
  m.prepare_inverse();
  return m;
}

}  // namespace exc::core
