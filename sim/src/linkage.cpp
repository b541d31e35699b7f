#include "exc/sim/linkage.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace exc::sim {
namespace {

constexpr double kPi = std::numbers::pi;

Vec2 add(Vec2 a, Vec2 b) {
  return {a.x + b.x, a.z + b.z};
}
Vec2 sub(Vec2 a, Vec2 b) {
  return {a.x - b.x, a.z - b.z};
}
double norm(Vec2 a) {
  return std::hypot(a.x, a.z);
}
// Counter-clockwise rotation by `ang` (x towards z).
Vec2 rot(double ang, Vec2 v) {
  const double c = std::cos(ang), s = std::sin(ang);
  return {c * v.x - s * v.z, s * v.x + c * v.z};
}

struct Frames {
  double psi1, psi2, psi3;  // absolute link directions in S0
  Vec2 f, g;
};

Frames frames(const GeometryConfig& geo, const std::array<double, kJoints>& q) {
  Frames fr{};
  fr.psi1 = q[0];
  fr.psi2 = q[0] + q[1];
  fr.psi3 = fr.psi2 + q[2];
  fr.f = rot(fr.psi1, {geo.boom_length_m, 0.0});
  fr.g = add(fr.f, rot(fr.psi2, {geo.stick_length_m, 0.0}));
  return fr;
}

// Four-bar closure in the stick frame: J at distance rocker from K and coupler from L, on the
// left of K -> L. Returns false when the circles do not meet.
// `link_local` is G -> L in the bucket frame (bucket_link_local()).
bool rocker_pin(const GeometryConfig& g, Vec2 link_local, double q3, Vec2& j_stick, Vec2& l_stick) {
  const Vec2 gpin{g.stick_length_m, 0.0};
  l_stick = add(gpin, rot(q3, link_local));
  const Vec2 dv = sub(l_stick, g.rocker_pivot_m);
  const double dd = norm(dv);
  if (dd < 1e-9) return false;
  const double r0 = g.rocker_length_m, r1 = g.coupler_length_m;
  const double a = (r0 * r0 - r1 * r1 + dd * dd) / (2.0 * dd);
  const double h2 = r0 * r0 - a * a;
  if (h2 < 0.0) return false;
  const double h = std::sqrt(h2);
  const Vec2 m = add(g.rocker_pivot_m, {a * dv.x / dd, a * dv.z / dd});
  j_stick = add(m, {-h * dv.z / dd, h * dv.x / dd});
  return true;
}

bool rocker_pin(const GeometryConfig& g, double q3, Vec2& j_stick, Vec2& l_stick) {
  return rocker_pin(g, bucket_link_local(g), q3, j_stick, l_stick);
}

}  // namespace

Vec2 bucket_link_local(const GeometryConfig& g) noexcept {
  return {g.bucket_link_radius_m * std::cos(g.bucket_link_angle_rad),
          g.bucket_link_radius_m * std::sin(g.bucket_link_angle_rad)};
}

double theta_to_q(int joint, double theta) noexcept {
  switch (joint) {
    case kBoom:
      return theta;
    case kStick:
      return theta - kPi;
    default:
      return -theta;
  }
}

double q_to_theta(int joint, double q) noexcept {
  switch (joint) {
    case kBoom:
      return q;
    case kStick:
      return q + kPi;
    default:
      return -q;
  }
}

ArmPins arm_pins(const GeometryConfig& g, const std::array<double, kJoints>& q) noexcept {
  const Frames fr = frames(g, q);
  ArmPins p{};
  p.c = {0.0, 0.0};
  p.a = g.boom_cyl_base_m;
  p.b = rot(fr.psi1, g.boom_cyl_rod_m);
  p.d = rot(fr.psi1, g.stick_cyl_base_m);
  p.f = fr.f;
  p.e = add(fr.f, rot(fr.psi2, g.stick_cyl_rod_m));
  p.i = add(fr.f, rot(fr.psi2, g.bucket_cyl_base_m));
  p.k = add(fr.f, rot(fr.psi2, g.rocker_pivot_m));
  p.g = fr.g;
  p.tip = add(fr.g, rot(fr.psi3, {g.bucket_tip_radius_m, 0.0}));
  Vec2 js{}, ls{};
  p.four_bar_closed = rocker_pin(g, q[2], js, ls);
  p.j = add(fr.f, rot(fr.psi2, js));
  p.l = add(fr.f, rot(fr.psi2, ls));
  return p;
}

bool cylinder_length(const GeometryConfig& g, Vec2 link_local, int joint, double q,
                     double& length_m) noexcept {
  switch (joint) {
    case kBoom:
      length_m = norm(sub(rot(q, g.boom_cyl_rod_m), g.boom_cyl_base_m));
      return true;
    case kStick: {
      // In the boom frame: D fixed, E = F + R(q2) E_stick.
      const Vec2 e = add({g.boom_length_m, 0.0}, rot(q, g.stick_cyl_rod_m));
      length_m = norm(sub(e, g.stick_cyl_base_m));
      return true;
    }
    default: {
      Vec2 j{}, l{};
      if (!rocker_pin(g, link_local, q, j, l)) return false;
      length_m = norm(sub(j, g.bucket_cyl_base_m));
      return true;
    }
  }
}

bool cylinder_length(const GeometryConfig& g, int joint, double q, double& length_m) noexcept {
  return cylinder_length(g, bucket_link_local(g), joint, q, length_m);
}

bool cylinder_moment_arm(const GeometryConfig& g, Vec2 link_local, int joint, double q,
                         double& dl_dq) noexcept {
  constexpr double h = 1e-6;
  double lp = 0.0, lm = 0.0;
  if (!cylinder_length(g, link_local, joint, q + h, lp) || !cylinder_length(g, link_local, joint, q - h, lm))
    return false;
  dl_dq = (lp - lm) / (2.0 * h);
  return true;
}

bool cylinder_moment_arm(const GeometryConfig& g, int joint, double q, double& dl_dq) noexcept {
  return cylinder_moment_arm(g, bucket_link_local(g), joint, q, dl_dq);
}

bool compute_stroke_limits(const PlantConfig& c, JointRanges& out, std::string& why) {
  constexpr std::array<const char*, kJoints> names{"boom", "stick", "bucket"};
  // Hinge-angle windows where each joint can physically be.
  constexpr std::array<double, kJoints> lo{-0.49 * kPi, -0.99 * kPi, -0.99 * kPi};
  constexpr std::array<double, kJoints> hi{0.49 * kPi, -0.01 * kPi, 0.6 * kPi};
  for (int j = 0; j < kJoints; ++j) {
    const CylinderConfig& cyl = c.cylinders[j];
    auto inside = [&](double q, double& len) {
      return cylinder_length(c.geometry, j, q, len) && len >= cyl.length_min_m && len <= cyl.length_max_m;
    };
    // The longest run of grid points inside the stroke is the working range.
    constexpr int kN = 2000;
    int best_start = -1, best_len = 0, run_start = -1;
    for (int k = 0; k <= kN + 1; ++k) {
      double len = 0.0;
      const double q = lo[j] + (hi[j] - lo[j]) * k / kN;
      const bool in = k <= kN && inside(q, len);
      if (in && run_start < 0) run_start = k;
      if (!in && run_start >= 0) {
        if (k - run_start > best_len) best_len = k - run_start, best_start = run_start;
        run_start = -1;
      }
    }
    std::ostringstream os;
    if (best_len < 20) {
      os << names[j] << " cylinder: the linkage never reaches a pose inside [length_min, length_max]";
      why = os.str();
      return false;
    }
    const double step = (hi[j] - lo[j]) / kN;
    auto refine = [&](double q_in, double q_out) {  // bisection on the stroke boundary
      for (int it = 0; it < 60; ++it) {
        const double m = 0.5 * (q_in + q_out);
        double len = 0.0;
        (inside(m, len) ? q_in : q_out) = m;
      }
      return q_in;
    };
    const double q_first = lo[j] + step * best_start;
    const double q_last = lo[j] + step * (best_start + best_len - 1);
    out.q_lower[j] = best_start > 0 ? refine(q_first, q_first - step) : q_first;
    out.q_upper[j] = best_start + best_len - 1 < kN ? refine(q_last, q_last + step) : q_last;
    double la = 0.0, lb = 0.0;
    (void)cylinder_length(c.geometry, j, out.q_lower[j], la);
    (void)cylinder_length(c.geometry, j, out.q_upper[j], lb);
    // Both ends must be stroke ends (not the edge of the search window or a linkage lock-up).
    const double tol = 1e-4;
    const bool ends_ok =
        std::min(la, lb) < cyl.length_min_m + tol && std::max(la, lb) > cyl.length_max_m - tol;
    if (!ends_ok) {
      os << names[j]
         << " cylinder: the linkage locks or leaves the joint window before the stroke ends (lengths " << la
         << " .. " << lb << " m at the range ends, stroke " << cyl.length_min_m << " .. " << cyl.length_max_m
         << " m)";
      why = os.str();
      return false;
    }
    // Monotonic over the range: the sign of dL/dq must not change.
    int sign = 0;
    for (int k = 0; k <= 200; ++k) {
      const double q = out.q_lower[j] + (out.q_upper[j] - out.q_lower[j]) * k / 200.0;
      double d = 0.0;
      if (!cylinder_moment_arm(c.geometry, j, q, d) || std::abs(d) < 1e-4) {
        os << names[j] << " cylinder: no moment arm (dead centre) inside its stroke";
        why = os.str();
        return false;
      }
      const int s = d > 0 ? 1 : -1;
      if (sign != 0 && s != sign) {
        os << names[j] << " cylinder: length is not monotonic in the joint angle over its stroke";
        why = os.str();
        return false;
      }
      sign = s;
    }
    // dL/dtheta = dL/dq * dq/dtheta, with dq/dtheta = +1 for boom and stick, -1 for the bucket.
    out.extend_sign_theta[j] = j == kBucket ? -sign : sign;
  }
  return true;
}

}  // namespace exc::sim
