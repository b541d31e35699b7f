// The soil of the simulated plant (docs/SOIL.md): a height profile along the arm plane
// that the bucket's cutting edge cuts, material that fills the bucket up to its heaped capacity
// and leaves it when the bucket is opened out of the ground, spoil that settles at its angle of
// repose. Cutting resistance: the fundamental earthmoving equation (Reece 1964; McKyes 1985,
// "Soil Cutting and Tillage", Ch. 4), the bucket taken as a blade of its width.
//
// Frames and units: S0 of docs/FRAMES.md (origin at the boom foot pin C, x forward, z up), SI
// (m, kg, N, Pa, s, rad). The profile is a row of cells of width dx() from x0(); each cell holds
// the bank (undisturbed, dense) surface and a layer of loose material on it (spoil, spill), so the
// surface is bank + loose. Masses: bank density gamma / g, loose density that over the swell factor.
// Volumes of the bucket's load are loose volumes (what SAE J296 heaped capacity measures).
//
// Conservation: material only moves between the cells and the bucket; material_mass_kg()
// (everything above a fixed datum plus the load) stays constant to rounding.
//
// Threading and real time: one thread at a time. The constructor and reset() allocate (the cell
// rows); step(), the getters, sample_profile() and deviation_from_line() neither allocate nor
// throw, so they may run inside the plant's step.
#pragma once

#include <array>
#include <vector>

#include "exc/sim/plant_config.hpp"

namespace exc::sim {

/// Points of the sampled profile in Truth and EXC_SIM_TRUTH (sim_truth_t.soil_profile_z).
inline constexpr int kSoilProfileSamples = 64;

/// The dimensionless factors of the fundamental earthmoving equation, docs/SOIL.md Eqs. (S2)-(S6)
/// (McKyes 1985 Ch. 4: two-dimensional wedge, no side effects), for rake angle alpha (blade to the
/// horizontal, on the side it travels towards), failure-plane angle beta, soil internal friction phi,
/// soil-tool friction delta [rad].
struct EarthmovingFactors {
  double n_gamma = 0.0;  ///< weight
  double n_c = 0.0;      ///< cohesion
  double n_ca = 0.0;     ///< adhesion (soil-tool)
  double n_q = 0.0;      ///< surcharge
  double n_a = 0.0;      ///< inertia (the rate term)
};
[[nodiscard]] EarthmovingFactors earthmoving_factors(double alpha_rad, double beta_rad, double phi_rad,
                                                     double delta_rad) noexcept;

/// One evaluation of the fundamental earthmoving equation, docs/SOIL.md Eq. (S1) (Reece 1964,
/// with McKyes' adhesion and inertia terms):
///   F = w (gamma d^2 N_gamma + c d N_c + c_a d N_ca + q d N_q + (gamma v^2 / g) d N_a),
/// minimised over the failure angle beta (the soil fails where it resists least). F acts on the
/// blade at delta to its normal, the adhesion c_a d w / sin(alpha) along it: horizontal
/// H = F sin(alpha + delta) + c_a d w cot(alpha) against the travel, vertical
/// V = F cos(alpha + delta) - c_a d w downwards (docs/SOIL.md Eq. (S7)).
struct CutResistance {
  double force_n = 0.0;        ///< F [N]
  double horizontal_n = 0.0;   ///< H, opposes the travel [N]
  double vertical_n = 0.0;     ///< V, > 0 pushes the blade down [N]
  double beta_rad = 0.0;       ///< the failure-plane angle that minimised F
  EarthmovingFactors factors;  ///< at that beta
};
/// depth_m: cut depth d (clamped to >= 0), width_m: w, speed_m_s: v, alpha_rad: rake angle
/// (clamped to [SoilConfig::rake_min_rad, 100 deg]). F is capped by the bearing capacity of the
/// face (d x w as a strip footing of width d, docs/SOIL.md Eq. (S11)).
[[nodiscard]] CutResistance fundamental_earthmoving_force(const SoilConfig& soil, double depth_m,
                                                          double width_m, double speed_m_s,
                                                          double alpha_rad) noexcept;

/// The cutting edge in one plant step, S0.
struct EdgeState {
  double x_m = 0.0;
  double z_m = 0.0;
  double vx_m_s = 0.0;
  double vz_m_s = 0.0;
  double bucket_angle_rad = 0.0;  ///< Theta of docs/FRAMES.md (pin->tip line, clockwise from +x)
  /// Direction the blade (bucket floor, heel -> edge) points, clockwise from +x: Theta plus the
  /// bucket's floor angle (GeometryConfig::bucket_bottom_rad) [rad]. Sets the rake angle.
  double blade_rad = 0.0;
  /// The bucket's body for its bearing on the soil (Eq. (S12)): the stick/bucket pin G and the
  /// heel (where the floor, from the edge along -blade, meets the back from G), S0 [m], and
  /// the bucket's angular velocity in the arm plane, counter-clockwise seen from the left [rad/s].
  bool has_body = false;  ///< false: the edge alone meets the soil
  double pin_x_m = 0.0;
  double pin_z_m = 0.0;
  double heel_x_m = 0.0;
  double heel_z_m = 0.0;
  double omega_rad_s = 0.0;
};

/// What step() did, for the truth.
struct SoilStepResult {
  std::array<double, 2> force_n{};  ///< force of the soil on the bucket at the edge, S0 (x, z) [N]
  double torque_y_nm = 0.0;         ///< with it, the moment about the edge, about S0 (MuJoCo) +y [N m]
  double body_bearing_n = 0.0;      ///< of force_n[1]: the body's bearing (S12) [N]
  double depth_m = 0.0;             ///< edge below the uncut surface around it (> 0: in the ground)
  double rake_rad = 0.0;            ///< alpha used
  double removed_kg = 0.0;          ///< material cut from the surface this step
  double dumped_kg = 0.0;           ///< material that left the bucket onto the surface this step
  double spilled_kg = 0.0;          ///< cut material that did not fit and stays in front of the edge
  double displaced_kg = 0.0;        ///< pushed aside by the body's bearing failure (S12), in front too
};

/// Deviation of the finished surface from a design line, over the cells whose centres lie
/// between the line's end points (x of start < x of end, either order accepted).
struct SurfaceDeviation {
  double rms_m = 0.0;      ///< sqrt(mean((z_surface - z_line)^2))
  double max_abs_m = 0.0;  ///< max |z_surface - z_line|
  double mean_m = 0.0;     ///< mean(z_surface - z_line): > 0 surface left above the line
  int samples = 0;         ///< cells used (0: the line lies outside the profile)
};

class Soil {
 public:
  /// `boom_foot_world_z_m` converts the config's world heights (surface_z_m) to S0.
  /// Throws std::invalid_argument for an unusable config (validate_plant refuses those first).
  Soil(const SoilConfig& config, double boom_foot_world_z_m);

  /// Back to the initial surface with an empty bucket.
  void reset() noexcept;
  /// The edge jumped (Plant::set_pose): the next step() starts a new sweep where the edge is.
  void forget_edge() noexcept { have_prev_ = false; }

  /// One plant step of `dt_s`: cuts the surface where the edge passed below it, loads the bucket
  /// (the rest spills in front of the edge), empties it when opened out of the ground (onto the
  /// surface under the edge), lets loose material settle at its angle of repose, and returns the
  /// resistance of the soil on the edge.
  SoilStepResult step(const EdgeState& edge, double dt_s) noexcept;

  // ---- the surface ------------------------------------------------------------------------------
  [[nodiscard]] int cells() const noexcept { return static_cast<int>(bank_.size()); }
  [[nodiscard]] double x0() const noexcept { return x0_; }  ///< S0 x of the first cell's centre [m]
  [[nodiscard]] double dx() const noexcept { return dx_; }  ///< cell width [m]
  [[nodiscard]] double x_end() const noexcept { return x0_ + dx_ * (cells() - 1); }
  /// Surface height (bank + loose) in S0 at x, linear between cell centres, held flat beyond the
  /// ends [m]. The soil exists only over [x0 - dx/2, x_end + dx/2]; elsewhere the edge meets no soil.
  [[nodiscard]] double surface_z(double x_m) const noexcept;
  [[nodiscard]] double cell_surface_z(int i) const noexcept { return bank_[i] + loose_[i]; }
  [[nodiscard]] double cell_bank_z(int i) const noexcept { return bank_[i]; }
  [[nodiscard]] double cell_loose_m(int i) const noexcept { return loose_[i]; }
  [[nodiscard]] double initial_surface_z(double x_m) const noexcept;
  /// kSoilProfileSamples heights at x0_out + k dx_out, evenly over the whole profile.
  void sample_profile(std::array<double, kSoilProfileSamples>& z_m, double& x0_out_m,
                      double& dx_out_m) const noexcept;
  /// Design line from `start` to `end` (S0 points, m).
  [[nodiscard]] SurfaceDeviation deviation_from_line(Vec2 start, Vec2 end) const noexcept;
  /// Bank volume removed from the initial surface so far, per metre of width integrated [m^2]
  /// (sum over cells of max(0, initial - bank) dx).
  [[nodiscard]] double excavated_area_m2() const noexcept;

  // ---- the bucket -------------------------------------------------------------------------------
  [[nodiscard]] double load_kg() const noexcept { return load_kg_; }
  [[nodiscard]] double load_m3() const noexcept { return load_kg_ / loose_density_; }  ///< loose
  [[nodiscard]] double capacity_m3() const noexcept { return cfg_.bucket_capacity_m3; }
  [[nodiscard]] double fill_fraction() const noexcept { return load_m3() / cfg_.bucket_capacity_m3; }

  // ---- conservation and parameters ------------------------------------------------------------
  /// Everything above the datum (1 m below the lowest initial point) plus the bucket's load and
  /// what was pushed off the strip's ends [kg].
  [[nodiscard]] double material_mass_kg() const noexcept;
  /// Material the bucket pushed past an end of the strip: it left the modelled surface [kg].
  [[nodiscard]] double off_strip_kg() const noexcept { return off_strip_kg_; }
  [[nodiscard]] double bank_density_kg_m3() const noexcept { return bank_density_; }
  [[nodiscard]] double loose_density_kg_m3() const noexcept { return loose_density_; }
  [[nodiscard]] const SoilConfig& config() const noexcept { return cfg_; }

 private:
  [[nodiscard]] int cell_of(double x_m) const noexcept;
  void deposit(double x_m, double kg, int wall_cell, int wall_dir) noexcept;
  void settle(int wall_cell) noexcept;
  [[nodiscard]] double bearing_capacity(double depth_m, double width_m) const noexcept;
  double body_bearing(const EdgeState& e, SoilStepResult& r) noexcept;

  SoilConfig cfg_;
  double x0_ = 0.0;
  double dx_ = 0.02;
  double bank_density_ = 1800.0;
  double loose_density_ = 1440.0;
  double datum_z_ = -10.0;
  double bearing_nq_ = 0.0;  ///< Vesic's factors of Eq. (S11), from phi
  double bearing_nc_ = 0.0;
  double bearing_ng_ = 0.0;
  std::vector<double> initial_;
  std::vector<double> bank_;
  std::vector<double> loose_;
  std::vector<int> move_a_;    ///< settle(): the pairs that moved in one sweep (ascending)
  std::vector<int> move_b_;    ///< and in the next
  double repose_slope_ = 0.0;  ///< tan(repose angle)
  double load_kg_ = 0.0;
  double off_strip_kg_ = 0.0;
  double prev_x_ = 0.0;
  double prev_z_ = 0.0;
  bool have_prev_ = false;
  int dirty_lo_ = 0;  ///< cells that may break the angle of repose (settle() works on these)
  int dirty_hi_ = -1;
};

}  // namespace exc::sim
