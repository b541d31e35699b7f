// The earthmoving soil: docs/SOIL.md has the model, its equations (S1)-(S10) and their sources.
#include "exc/sim/soil.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace exc::sim {
namespace {

constexpr double kG = 9.81;
constexpr double kPi = std::numbers::pi;
// Above this rake the blade leans over its own edge and the wedge of (S1) has no meaningful
// equilibrium (D of (S2)-(S6) tends to 0 and F to infinity): the resistance is taken at it.
constexpr double kRakeMax = 100.0 * kPi / 180.0;

// Eq. (S11): q = c N_c + gamma D N_q + gamma B N_gamma / 2 (strip footing, Vesic's factors).
double strip_bearing_capacity(const SoilConfig& s, double depth_m, double width_m) {
  const double phi = s.friction_angle_rad;
  const double nq = std::exp(kPi * std::tan(phi)) * std::pow(std::tan(kPi / 4.0 + phi / 2.0), 2.0);
  const double nc = (nq - 1.0) / std::tan(phi);
  const double ng = 2.0 * (nq + 1.0) * std::tan(phi);
  return s.cohesion_pa * nc + s.unit_weight_n_m3 * std::max(0.0, depth_m) * nq +
         0.5 * s.unit_weight_n_m3 * std::max(0.0, width_m) * ng;
}

// The alpha-only parts of Eqs. (S2)-(S6), computed once per evaluation of (S1).
struct AlphaTerms {
  double cot_a;
  double cos_ad;  // cos(alpha + delta)
  double sin_ad;  // sin(alpha + delta)
};

EarthmovingFactors factors(const AlphaTerms& a, double beta, double phi) {
  const double tan_b = std::tan(beta);
  const double cot_b = 1.0 / tan_b;
  const double cot_bp = 1.0 / std::tan(beta + phi);
  // Common denominator: the projection of the blade force on the direction normal to the
  // failure-plane reaction (the reaction's own direction drops out of the balance).
  const double den = a.cos_ad + a.sin_ad * cot_bp;
  if (!(den > 1e-9)) {
    const double inf = std::numeric_limits<double>::infinity();
    return {inf, inf, inf, inf, inf};
  }
  EarthmovingFactors f;
  f.n_gamma = (a.cot_a + cot_b) / (2.0 * den);                 // (S2) wedge weight
  f.n_c = (1.0 + cot_b * cot_bp) / den;                        // (S3) cohesion, failure plane
  f.n_ca = (1.0 - a.cot_a * cot_bp) / den;                     // (S4) adhesion, blade
  f.n_q = (a.cot_a + cot_b) / den;                             // (S5) surcharge
  f.n_a = (tan_b + cot_bp) / (den * (1.0 + tan_b * a.cot_a));  // (S6) inertia
  return f;
}

// Resistance of one failure-plane angle (Eq. (S1)); +inf where the wedge has no equilibrium
// (the denominator of Eqs. (S2)-(S6) <= 0), so the minimum never picks such a beta.
double fee_force(const SoilConfig& s, double d, double w, double v, const AlphaTerms& a, double beta,
                 EarthmovingFactors& f) {
  f = factors(a, beta, s.friction_angle_rad);
  if (!std::isfinite(f.n_gamma)) return std::numeric_limits<double>::infinity();
  const double g = s.unit_weight_n_m3;
  return w * (g * d * d * f.n_gamma + s.cohesion_pa * d * f.n_c + s.adhesion_pa * d * f.n_ca +
              s.surcharge_pa * d * f.n_q + g * v * v / kG * d * f.n_a);
}

}  // namespace

EarthmovingFactors earthmoving_factors(double alpha, double beta, double phi, double delta) noexcept {
  return factors({1.0 / std::tan(alpha), std::cos(alpha + delta), std::sin(alpha + delta)}, beta, phi);
}

CutResistance fundamental_earthmoving_force(const SoilConfig& s, double depth_m, double width_m,
                                            double speed_m_s, double alpha_rad) noexcept {
  CutResistance r;
  const double d = std::max(0.0, depth_m);
  if (d <= 0.0 || width_m <= 0.0) return r;
  const double alpha = std::clamp(alpha_rad, s.rake_min_rad, kRakeMax);
  // The inertia term grows with v^2; beyond a few m/s an edge is not cutting but flying.
  const double v = std::min(std::abs(speed_m_s), 3.0);
  // The soil fails on the plane of least resistance (passive failure): minimise F over beta in
  // (0, pi - phi). A coarse scan finds the basin (F(beta) is unimodal where finite, but +inf
  // outside the wedge's equilibrium range), golden-section search refines it.
  const double lo = 0.02, hi = std::min(kPi - s.friction_angle_rad, kPi / 2.0 + 0.5) - 0.02;
  constexpr int kScan = 12;
  const AlphaTerms at{1.0 / std::tan(alpha), std::cos(alpha + s.tool_friction_rad),
                      std::sin(alpha + s.tool_friction_rad)};
  EarthmovingFactors f;
  double best = std::numeric_limits<double>::infinity(), best_beta = lo;
  for (int k = 0; k <= kScan; ++k) {
    const double b = lo + (hi - lo) * k / kScan;
    const double F = fee_force(s, d, width_m, v, at, b, f);
    if (F < best) best = F, best_beta = b;
  }
  const double step = (hi - lo) / kScan;
  double a = std::max(lo, best_beta - step), c = std::min(hi, best_beta + step);
  constexpr double kInvPhi = 0.6180339887498949;
  double x1 = c - kInvPhi * (c - a), x2 = a + kInvPhi * (c - a);
  double f1 = fee_force(s, d, width_m, v, at, x1, f), f2 = fee_force(s, d, width_m, v, at, x2, f);
  for (int it = 0; it < 14; ++it) {
    if (f1 < f2) {
      c = x2, x2 = x1, f2 = f1;
      x1 = c - kInvPhi * (c - a);
      f1 = fee_force(s, d, width_m, v, at, x1, f);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + kInvPhi * (c - a);
      f2 = fee_force(s, d, width_m, v, at, x2, f);
    }
  }
  const double beta = 0.5 * (a + c);
  double F = fee_force(s, d, width_m, v, at, beta, r.factors);
  if (!std::isfinite(F) || F > best)
    F = fee_force(s, d, width_m, v, at, best_beta, r.factors), r.beta_rad = best_beta;
  else
    r.beta_rad = beta;
  if (!std::isfinite(F)) return CutResistance{};
  // The face cannot be pushed harder than the soil in front of it bears (its d x w loaded as a
  // strip footing of width d, Eq. (S11)); only near-degenerate wedges reach this.
  r.force_n = std::clamp(F, 0.0, strip_bearing_capacity(s, d, d) * d * width_m);
  // Eq. (S7): the blade force at delta to the blade normal, plus the adhesion along the blade.
  const double ca = s.adhesion_pa * d * width_m;
  r.horizontal_n = r.force_n * std::sin(alpha + s.tool_friction_rad) + ca / std::tan(alpha);
  r.vertical_n = r.force_n * std::cos(alpha + s.tool_friction_rad) - ca;
  return r;
}

Soil::Soil(const SoilConfig& config, double boom_foot_world_z_m) : cfg_(config) {
  if (!(cfg_.resolution_m > 0.0) || !(cfg_.length_m >= 4.0 * cfg_.resolution_m))
    throw std::invalid_argument("soil: length_m must be at least 4 cells of resolution_m");
  if (!(cfg_.bucket_width_m > 0.0) || !(cfg_.bucket_capacity_m3 > 0.0) || !(cfg_.unit_weight_n_m3 > 0.0) ||
      !(cfg_.swell_factor >= 1.0))
    throw std::invalid_argument("soil: bucket width, capacity, unit weight must be > 0, swell >= 1");
  const auto n = static_cast<std::size_t>(std::lround(cfg_.length_m / cfg_.resolution_m));
  dx_ = cfg_.length_m / static_cast<double>(n);
  x0_ = cfg_.x_min_m + 0.5 * dx_;
  bank_density_ = cfg_.unit_weight_n_m3 / kG;
  const double phi = cfg_.friction_angle_rad;
  bearing_nq_ = std::exp(kPi * std::tan(phi)) * std::pow(std::tan(kPi / 4.0 + phi / 2.0), 2.0);
  bearing_nc_ = (bearing_nq_ - 1.0) / std::tan(phi);
  bearing_ng_ = 2.0 * (bearing_nq_ + 1.0) * std::tan(phi);
  loose_density_ = bank_density_ / cfg_.swell_factor;
  initial_.resize(n);
  const int np = cfg_.profile_points;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = x0_ + dx_ * static_cast<double>(i);
    double z = cfg_.surface_z_m - boom_foot_world_z_m;
    if (np >= 2) {
      // Eq. (S8): piecewise linear through the breakpoints, flat beyond them.
      const auto& px = cfg_.profile_x_m;
      const auto& pz = cfg_.profile_z_m;
      if (x <= px[0]) {
        z = pz[0];
      } else if (x >= px[np - 1]) {
        z = pz[np - 1];
      } else {
        int k = 0;
        while (k + 1 < np - 1 && x > px[k + 1]) ++k;
        z = pz[k] + (pz[k + 1] - pz[k]) * (x - px[k]) / (px[k + 1] - px[k]);
      }
    }
    initial_[i] = z;
  }
  datum_z_ = *std::min_element(initial_.begin(), initial_.end()) - 1.0;
  bank_ = initial_;
  loose_.assign(n, 0.0);
  move_a_.assign(n, 0);
  move_b_.assign(n, 0);
  repose_slope_ = std::tan(cfg_.repose_angle_rad);
}

void Soil::reset() noexcept {
  std::copy(initial_.begin(), initial_.end(), bank_.begin());
  std::fill(loose_.begin(), loose_.end(), 0.0);
  load_kg_ = 0.0;
  off_strip_kg_ = 0.0;
  have_prev_ = false;
  dirty_lo_ = 0;
  dirty_hi_ = -1;
}

int Soil::cell_of(double x_m) const noexcept {
  const double u = (x_m - (x0_ - 0.5 * dx_)) / dx_;
  if (!(u >= 0.0) || u >= static_cast<double>(cells())) return -1;
  return static_cast<int>(u);
}

double Soil::surface_z(double x_m) const noexcept {
  const int n = cells();
  const double u = (x_m - x0_) / dx_;
  if (!(u > 0.0)) return cell_surface_z(0);
  if (u >= n - 1) return cell_surface_z(n - 1);
  const int i = static_cast<int>(u);
  const double t = u - i;
  return (1.0 - t) * cell_surface_z(i) + t * cell_surface_z(i + 1);
}

double Soil::initial_surface_z(double x_m) const noexcept {
  const int n = cells();
  const double u = (x_m - x0_) / dx_;
  if (!(u > 0.0)) return initial_[0];
  if (u >= n - 1) return initial_[static_cast<std::size_t>(n - 1)];
  const auto i = static_cast<std::size_t>(u);
  const double t = u - static_cast<double>(i);
  return (1.0 - t) * initial_[i] + t * initial_[i + 1];
}

void Soil::deposit(double x_m, double kg, int wall_cell, int wall_dir) noexcept {
  if (!(kg > 0.0)) return;
  // Eq. (S9): the material comes to rest as a pile at its angle of repose around x_m: the new
  // surface is max(s(x), h - |x - x_m| tan(repose)) with the level h that holds exactly its
  // volume (bisection on h; the filled area grows monotonically with h). The search runs over a
  // window of cells around x_m, doubled until the pile does not reach its ends. With wall_dir != 0
  // the bucket stands at wall_cell: only the cells beyond it in wall_dir receive material.
  const int n = cells();
  // Pushed past an end of the strip (the bucket at its first or last cell, travelling out): the
  // material leaves the modelled strip. It is kept in off_strip_kg(), not stacked on the end
  // cell: a pile of a push's worth of soil on one 2 cm cell stood 225 m high and threw the
  // bucket through it at 27 rad/s (the soak's false "inclinometer jump" faults).
  if (wall_dir != 0 && (wall_cell + wall_dir < 0 || wall_cell + wall_dir > n - 1)) {
    off_strip_kg_ += kg;
    return;
  }
  const double xp = std::clamp(x_m, x0_, x_end());
  int ic = std::clamp(cell_of(xp), 0, n - 1);
  if (wall_dir != 0 && (ic - wall_cell) * wall_dir <= 0) ic = std::clamp(wall_cell + wall_dir, 0, n - 1);
  const double area = kg / (loose_density_ * cfg_.bucket_width_m);  // m^2 in the arm plane
  const double slope = repose_slope_;
  auto add_at = [&](int i, double h) {
    if (wall_dir != 0 && (i - wall_cell) * wall_dir <= 0) return 0.0;
    return std::max(0.0, h - std::abs(x0_ + dx_ * i - xp) * slope - cell_surface_z(i));
  };
  int lo = 0, hi = n - 1;
  double h = 0.0;
  for (int half = 8;; half *= 2) {
    lo = std::max(0, ic - half), hi = std::min(n - 1, ic + half);
    double top = cell_surface_z(ic), low = top;
    for (int i = lo; i <= hi; ++i)
      top = std::max(top, cell_surface_z(i)), low = std::min(low, cell_surface_z(i));
    double h_lo = low, h_hi = top + area / dx_ + slope * dx_;
    auto filled = [&](double level) {
      double a = 0.0;
      for (int i = lo; i <= hi; ++i) a += add_at(i, level);
      return a * dx_;
    };
    for (int it = 0; it < 48 && h_hi - h_lo > 1e-10; ++it) {
      const double mid = 0.5 * (h_lo + h_hi);
      (filled(mid) < area ? h_lo : h_hi) = mid;
    }
    h = h_hi;
    const bool open_lo = lo > 0 && add_at(lo, h) > 0.0, open_hi = hi < n - 1 && add_at(hi, h) > 0.0;
    if (!open_lo && !open_hi) break;
  }
  double got = 0.0;
  for (int i = lo; i <= hi; ++i) got += add_at(i, h);
  got *= dx_;
  if (!(got > 0.0)) {
    loose_[static_cast<std::size_t>(ic)] += area / dx_;  // thinner than rounding: the cell under x_m
    return;
  }
  // Scale so that the cells receive exactly `area` (mass conservation to rounding).
  const double k = area / got;
  for (int i = lo; i <= hi; ++i) {
    const double add = add_at(i, h);
    if (add > 0.0) {
      loose_[static_cast<std::size_t>(i)] += add * k;
      dirty_lo_ = dirty_hi_ < dirty_lo_ ? i : std::min(dirty_lo_, i);
      dirty_hi_ = std::max(dirty_hi_, i);
    }
  }
}

void Soil::settle(int wall_cell) noexcept {
  // Eq. (S10): loose material steeper than its angle of repose slides to the lower neighbour, half
  // the excess at a time (the pair's mean), at most a few sweeps per step over the cells touched.
  if (dirty_hi_ < dirty_lo_) return;
  const int n = cells();
  const double lim = repose_slope_ * dx_;
  int lo = std::max(0, dirty_lo_ - 1), hi = std::min(n - 1, dirty_hi_ + 1);
  bool moved = false;
  // One pair (i, i + 1), in sweep order; records i when it moves.
  auto relax = [&](int i, int* moves, int& count) __attribute__((always_inline)) {
    if (wall_cell >= 0 && (i == wall_cell || i + 1 == wall_cell)) return false;
    const auto a = static_cast<std::size_t>(i), b = a + 1;
    const double diff = cell_surface_z(i) - cell_surface_z(i + 1);
    double m = 0.0;
    if (diff > lim + 1e-12)
      m = std::min(0.5 * (diff - lim), loose_[a]);
    else if (-diff > lim + 1e-12)
      m = -std::min(0.5 * (-diff - lim), loose_[b]);
    if (m == 0.0) return false;
    loose_[a] -= m;
    loose_[b] += m;
    moved = true;
    if (i == lo) lo = std::max(0, lo - 1);
    if (i + 1 == hi) hi = std::min(n - 1, hi + 1);
    moves[count++] = i;
    return true;
  };
  // The first sweep visits every pair of the range. A pair whose two cells have not changed since
  // it last moved nothing moves nothing again, so the later sweeps visit only the pairs a move can
  // have unsettled, in the same order: j - 1 and j for each pair j that moved in the previous
  // sweep (j's cells changed after j - 1 was visited), i + 1 after pair i moves in this sweep,
  // and the pair the range grew by at its low end. The pairs left out would compute m = 0, so the
  // cells come out bit for bit as with full sweeps, at a fraction of the cost on a long range.
  int* prev = move_a_.data();
  int* next = move_b_.data();
  int n_prev = 0;
  int prev_lo = lo;
  for (int i = lo; i < hi; ++i) relax(i, prev, n_prev);
  for (int sweep = 1; sweep < 4 && moved; ++sweep) {
    moved = false;
    int n_next = 0;
    int last = lo - 1;                    // the last pair visited in this sweep
    int k = 0;                            // into prev
    int pending = lo < prev_lo ? lo : n;  // next pair a move of this sweep (or the growth) asks for
    const int start_lo = lo;
    for (;;) {
      while (k < n_prev && prev[k] <= last) ++k;
      int cand = pending;
      if (k < n_prev) cand = std::min(cand, std::max(prev[k] - 1, last + 1));
      if (cand >= hi) break;
      pending = n;
      if (relax(cand, next, n_next)) pending = cand + 1;
      last = cand;
    }
    prev_lo = start_lo;
    std::swap(prev, next);
    n_prev = n_next;
  }
  if (moved) {
    dirty_lo_ = lo, dirty_hi_ = hi;
  } else {
    dirty_lo_ = 0, dirty_hi_ = -1;
  }
}

SoilStepResult Soil::step(const EdgeState& e, double /*dt_s*/) noexcept {
  SoilStepResult r;
  const int n = cells();
  if (!std::isfinite(e.x_m) || !std::isfinite(e.z_m) || !std::isfinite(e.vx_m_s) || !std::isfinite(e.vz_m_s))
    return r;  // a diverged plant: no soil rather than NaN in the surface
  if (!have_prev_) prev_x_ = e.x_m, prev_z_ = e.z_m, have_prev_ = true;
  const int i = cell_of(e.x_m);
  // The cut depth is measured against the uncut surface around the edge (two cells either side):
  // the cell under the edge is the one it has just lowered to its own height.
  if (i >= 0) {
    double zs = cell_surface_z(i);
    for (int k = std::max(0, i - 2); k <= std::min(n - 1, i + 2); ++k) zs = std::max(zs, cell_surface_z(k));
    r.depth_m = zs - e.z_m;
  } else {
    r.depth_m = 0.0;
  }
  const bool in_ground = r.depth_m > 0.0;
  const double travel = std::abs(e.vx_m_s) > 1e-3 ? (e.vx_m_s > 0.0 ? 1.0 : -1.0) : -1.0;

  // Cut: every cell the edge swept this step is lowered to the edge's height there; the loose
  // layer goes first, then the bank.
  const int c0 = cell_of(std::min(prev_x_, e.x_m)), c1 = cell_of(std::max(prev_x_, e.x_m));
  if (c0 >= 0 || c1 >= 0) {
    const int a = c0 >= 0 ? c0 : 0, b = c1 >= 0 ? c1 : n - 1;
    const double span = e.x_m - prev_x_;
    for (int k = a; k <= b; ++k) {
      const double xc = x0_ + dx_ * k;
      const double t = std::abs(span) > 1e-12 ? std::clamp((xc - prev_x_) / span, 0.0, 1.0) : 1.0;
      const double ze = prev_z_ + t * (e.z_m - prev_z_);
      const double cut = cell_surface_z(k) - ze;
      if (cut <= 0.0) continue;
      const auto u = static_cast<std::size_t>(k);
      const double from_loose = std::min(cut, loose_[u]);
      loose_[u] -= from_loose;
      bank_[u] -= cut - from_loose;
      r.removed_kg +=
          (from_loose * loose_density_ + (cut - from_loose) * bank_density_) * dx_ * cfg_.bucket_width_m;
      dirty_lo_ = dirty_hi_ < dirty_lo_ ? std::max(0, k - 1) : std::min(dirty_lo_, std::max(0, k - 1));
      dirty_hi_ = std::max(dirty_hi_, std::min(n - 1, k + 1));
    }
  }
  prev_x_ = e.x_m, prev_z_ = e.z_m;

  // The bucket: what was cut goes in up to the heaped capacity (more spills in front of the edge,
  // where it travels to); out of the ground it holds what its angle lets it hold.
  const double capacity_kg = cfg_.bucket_capacity_m3 * loose_density_;
  load_kg_ += r.removed_kg;
  if (load_kg_ > capacity_kg) {
    r.spilled_kg = load_kg_ - capacity_kg;
    load_kg_ = capacity_kg;
    deposit(e.x_m + travel * 4.0 * dx_, r.spilled_kg, i, travel > 0.0 ? 1 : -1);
  }
  if (!in_ground && load_kg_ > 0.0) {
    const double span = cfg_.dump_begin_rad - cfg_.dump_end_rad;
    const double hold = std::clamp((e.bucket_angle_rad - cfg_.dump_end_rad) / span, 0.0, 1.0) * capacity_kg;
    if (load_kg_ > hold) {
      r.dumped_kg = load_kg_ - hold;
      load_kg_ = hold;
      deposit(e.x_m, r.dumped_kg, -1, 0);
    }
  }
  // The bucket in the ground is a wall the loose material does not slide through.
  settle(in_ground ? i : -1);

  // Resistance (Eqs. (S1)-(S7)) while the edge is in the ground.
  if (in_ground && i >= 0) {
    // Rake angle: the blade face (edge -> heel) against the travel direction.
    const double alpha = std::atan2(std::sin(e.blade_rad), travel * std::cos(e.blade_rad));
    r.rake_rad = std::clamp(alpha, cfg_.rake_min_rad, kRakeMax);
    const double speed = std::hypot(e.vx_m_s, e.vz_m_s);
    // A bucket cuts at most its own height (the back, heel -> pin); deeper, the soil above it
    // rides over its top and (S1) no longer describes it.
    const double d_cap =
        e.has_body ? std::max(0.1, std::hypot(e.pin_x_m - e.heel_x_m, e.pin_z_m - e.heel_z_m)) : 1.0;
    const CutResistance cr = fundamental_earthmoving_force(cfg_, std::min(r.depth_m, d_cap),
                                                           cfg_.bucket_width_m, speed, r.rake_rad);
    const double v0 = cfg_.rest_speed_m_s;
    const double gx = e.vx_m_s / std::sqrt(e.vx_m_s * e.vx_m_s + v0 * v0);
    r.force_n[0] = -gx * cr.horizontal_n;
    r.force_n[1] = -std::abs(gx) * cr.vertical_n;
    // Pushed straight in, the edge bears on the soil like a strip footing of its thickness
    // (Terzaghi's bearing capacity with Vesic's factors, Eq. (S11)).
    if (e.vz_m_s < 0.0) {
      const double gz = -e.vz_m_s / std::sqrt(e.vz_m_s * e.vz_m_s + v0 * v0);
      r.force_n[1] += gz * bearing_capacity(r.depth_m, cfg_.edge_thickness_m) * cfg_.edge_thickness_m *
                      cfg_.bucket_width_m;
    }
  }
  const double displaced = body_bearing(e, r);
  if (displaced > 0.0) {
    // Pushed out beyond the edge, on the side away from the body (heel -> edge).
    const double out = e.x_m >= e.heel_x_m ? 1.0 : -1.0;
    r.displaced_kg = displaced;
    deposit(e.x_m + out * 4.0 * dx_, displaced, i, out > 0.0 ? 1 : -1);
  }
  return r;
}

double Soil::bearing_capacity(double depth_m, double width_m) const noexcept {
  // Eq. (S11) with the factors computed once (the body samples call this 16 times a step).
  return cfg_.cohesion_pa * bearing_nc_ + cfg_.unit_weight_n_m3 * std::max(0.0, depth_m) * bearing_nq_ +
         0.5 * cfg_.unit_weight_n_m3 * std::max(0.0, width_m) * bearing_ng_;
}

double Soil::body_bearing(const EdgeState& e, SoilStepResult& r) noexcept {
  // Eq. (S12): the floor (edge -> heel) and the back (heel -> pin) do not cut; where they lie
  // below the surface the soil bears on them like a Winkler foundation, p = k_s e, vertically,
  // over the horizontal width each sample stands for. Where p would exceed the bearing capacity
  // (S11) the soil fails: the surface under that width is pushed down to where p = q_b and the
  // displaced mass is returned (it heaves up in front of the edge). A spring that yields, not a
  // rate law: it carries the arm at rest, it never pushes a buried bucket out (plastic), and it
  // is stable in the explicit 1 ms step (the damping is a 2 ms time constant on the same spring).
  if (!e.has_body || !(cfg_.body_modulus_n_m3 > 0.0)) return 0.0;
  constexpr int kPerSide = 8;
  constexpr double kTau = 0.002;
  const std::array<std::array<double, 4>, 2> sides{
      {{e.x_m, e.z_m, e.heel_x_m, e.heel_z_m}, {e.heel_x_m, e.heel_z_m, e.pin_x_m, e.pin_z_m}}};
  const int n = cells();
  double fz = 0.0, ty = 0.0, displaced_kg = 0.0;
  for (const auto& sd : sides) {
    const double hx = std::abs(sd[2] - sd[0]) / kPerSide;  // horizontal width per sample
    if (!(hx > 1e-6)) continue;
    for (int k = 0; k < kPerSide; ++k) {
      const double u = (k + 0.5) / kPerSide;
      const double x = sd[0] + u * (sd[2] - sd[0]), z = sd[1] + u * (sd[3] - sd[1]);
      if (cell_of(x) < 0) continue;
      const double emb = surface_z(x) - z;
      if (emb <= 0.0) continue;
      const double q = bearing_capacity(emb, hx);
      const double yield_emb = q / cfg_.body_modulus_n_m3;
      if (emb > yield_emb) {
        // Bearing failure: the cells under this sample sink to z + yield_emb.
        const int c0 = std::max(0, cell_of(x - 0.5 * hx)), c1 = cell_of(x + 0.5 * hx);
        for (int c = c0; c <= (c1 < 0 ? n - 1 : c1); ++c) {
          const auto i = static_cast<std::size_t>(c);
          const double cut = cell_surface_z(c) - (z + yield_emb);
          if (cut <= 0.0) continue;
          const double from_loose = std::min(cut, loose_[i]);
          loose_[i] -= from_loose;
          bank_[i] -= cut - from_loose;
          displaced_kg +=
              (from_loose * loose_density_ + (cut - from_loose) * bank_density_) * dx_ * cfg_.bucket_width_m;
        }
      }
      // Vertical velocity of this point of the rigid bucket: v_edge + omega x (p - edge).
      const double vz = e.vz_m_s + e.omega_rad_s * (x - e.x_m);
      const double p = std::clamp(cfg_.body_modulus_n_m3 * (std::min(emb, yield_emb) - kTau * vz), 0.0, q);
      const double f = p * hx * cfg_.bucket_width_m;
      fz += f;
      ty -= (x - e.x_m) * f;  // tau_y = r_z F_x - r_x F_z
    }
  }
  r.force_n[1] += fz;
  r.torque_y_nm += ty;
  r.body_bearing_n = fz;
  return displaced_kg;
}

void Soil::sample_profile(std::array<double, kSoilProfileSamples>& z_m, double& x0_out_m,
                          double& dx_out_m) const noexcept {
  x0_out_m = x0_;
  dx_out_m = (x_end() - x0_) / (kSoilProfileSamples - 1);
  for (int k = 0; k < kSoilProfileSamples; ++k)
    z_m[static_cast<std::size_t>(k)] = surface_z(x0_ + dx_out_m * k);
}

SurfaceDeviation Soil::deviation_from_line(Vec2 start, Vec2 end) const noexcept {
  SurfaceDeviation d;
  if (start.x > end.x) std::swap(start, end);
  if (!(end.x > start.x)) return d;
  const double slope = (end.z - start.z) / (end.x - start.x);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < cells(); ++i) {
    const double x = x0_ + dx_ * i;
    if (x < start.x || x > end.x) continue;
    const double e = cell_surface_z(i) - (start.z + slope * (x - start.x));
    sum += e;
    sum2 += e * e;
    d.max_abs_m = std::max(d.max_abs_m, std::abs(e));
    ++d.samples;
  }
  if (d.samples > 0) {
    d.mean_m = sum / d.samples;
    d.rms_m = std::sqrt(sum2 / d.samples);
  }
  return d;
}

double Soil::excavated_area_m2() const noexcept {
  double a = 0.0;
  for (std::size_t i = 0; i < bank_.size(); ++i) a += std::max(0.0, initial_[i] - bank_[i]);
  return a * dx_;
}

double Soil::material_mass_kg() const noexcept {
  double bank = 0.0, loose = 0.0;
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    bank += bank_[i] - datum_z_;
    loose += loose_[i];
  }
  return (bank * bank_density_ + loose * loose_density_) * dx_ * cfg_.bucket_width_m + load_kg_ +
         off_strip_kg_;
}

}  // namespace exc::sim
