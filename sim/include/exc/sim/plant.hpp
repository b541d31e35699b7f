// The mechanical + hydraulic plant: a MuJoCo 2.2 model generated from a PlantConfig, driven by
// the hydraulics of hydraulics.hpp, with a resistive soil. No CAN here: the inclinometers and
// the PLC live in sim_bus.hpp and read this plant.
//
// MJCF (generate_mjcf): bodies boom, stick, bucket on hinge joints about -y (so positive hinge
// angles turn x towards z, counter-clockwise seen from the machine's left), hinge ranges = the
// cylinder stroke limits (the true end stops); boom and stick cylinders are spatial tendons
// between their pin sites with a motor actuator each (ctrl = rod force [N]); the bucket cylinder
// acts through the computed four-bar linkage (linkage.hpp) as a generalised force on the bucket
// hinge; the specific force at the four inclinometer sites is what MuJoCo's accelerometer sensors
// there read (mjcf() carries those sensors; the simulated model computes their reading itself, see
// specific_force()); a ground plane and a visual soil box (in mjcf() only: the simulated model
// omits what only a viewer needs, see generate_mjcf). Contacts are disabled: the soil is a computed force at
// the bucket's cutting edge (the tip site): with soil.model earthmoving the Soil of soil.hpp (surface cut,
// bucket load added to the bucket body's mass, spoil), with model tip the old depth-proportional
// force, with none nothing.
//
// Threading: one thread at a time. step() and the getters do not allocate or throw.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "exc/core/arm_model.hpp"
#include "exc/sim/hydraulics.hpp"
#include "exc/sim/linkage.hpp"
#include "exc/sim/plant_config.hpp"
#include "exc/sim/soil.hpp"

struct mjModel_;
struct mjData_;

namespace exc::sim {

/// Ground truth for benchmarks and tests only: controllers must never read it.
struct Truth {
  std::int64_t time_ns = 0;                   ///< simulated time
  std::array<double, kJoints> theta_rad{};    ///< theta of arm_model.hpp
  std::array<double, kJoints> omega_rad_s{};  ///< d theta / dt
  std::array<double, 2> stick_end_m{};        ///< G (stick/bucket pin) in S0 (x, z)
  std::array<double, 2> tip_m{};              ///< bucket tip in S0 (x, z)
  double bucket_angle_rad = 0.0;              ///< Theta of arm_model.hpp
  double soil_surface_z_m = 0.0;              ///< soil surface height in S0 at the tip's x
  double soil_x_min_m = 0.0;                  ///< soil starts at this S0 x
  double tip_depth_m = 0.0;                   ///< > 0: tip below the soil surface (cut depth)
  std::array<double, 2> soil_force_n{};       ///< force of the soil on the tip (x, z) [N]
  // ---- the earthmoving soil, docs/SOIL.md (all 0 unless soil.model is earthmoving) -------------
  double bucket_load_kg = 0.0;        ///< material in the bucket
  double bucket_fill_m3 = 0.0;        ///< its loose volume
  double bucket_fill_fraction = 0.0;  ///< of the heaped capacity
  double soil_mass_kg = 0.0;          ///< Soil::material_mass_kg(): constant (conservation)
  double soil_profile_x0_m = 0.0;     ///< S0 x of soil_profile_z_m[0]
  double soil_profile_dx_m = 0.0;     ///< spacing of soil_profile_z_m
  std::array<double, kSoilProfileSamples> soil_profile_z_m{};  ///< surface heights in S0
  std::array<double, kJoints> duty{};                          ///< applied valve duty [-1, 1]
  std::array<double, kJoints> spool{};                         ///< spool positions [-1, 1], + = extend
  std::array<double, kJoints> p_a_pa{};
  std::array<double, kJoints> p_b_pa{};
  std::array<double, kJoints> cylinder_length_m{};
  std::array<double, kJoints> cylinder_force_n{};
  double pump_pressure_pa = 0.0;
  double pump_flow_m3_s = 0.0;
  double flow_share = 1.0;     ///< < 1 while the pump saturates
  std::uint8_t plc_state = 0;  ///< exc::can::PlcState (filled by SimBus)
};

/// MJCF text for a plant (ranges from compute_stroke_limits). `visual` adds the geoms (ground,
/// soil box, chassis, link capsules), the sites no physics reads (bucket_cyl_base,
/// rocker_pivot) and the four accelerometer sensors: for a viewer. The plant simulates the model
/// without them, which has the same dynamics (contacts disabled, inertias given explicitly) at
/// less kinematics per step, and computes the accelerometers' reading itself.
[[nodiscard]] std::string generate_mjcf(const PlantConfig& config, const JointRanges& ranges,
                                        bool visual = true);

class Plant {
 public:
  /// Builds the MuJoCo model; throws std::runtime_error with MuJoCo's message on failure.
  explicit Plant(PlantConfig config);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// Valve duties [-1, 1], theta sign (what the PLC applies).
  void set_duty(const std::array<double, kJoints>& duty) noexcept { hyd_.set_duty(duty); }
  /// One MuJoCo step of config().timestep_s.
  void step() noexcept;

  /// Puts the arm at rest at `theta` (clamped into the stroke limits) with pressures that hold
  /// it; clears the valve history. For tests, sweeps and start-up.
  void set_pose(const std::array<double, kJoints>& theta_rad) noexcept;

  [[nodiscard]] std::int64_t time_ns() const noexcept { return time_ns_; }
  [[nodiscard]] std::int64_t step_ns() const noexcept { return step_ns_; }
  [[nodiscard]] const PlantConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const JointRanges& ranges() const noexcept { return ranges_; }
  [[nodiscard]] const Hydraulics& hydraulics() const noexcept { return hyd_; }
  /// Joint limits in the theta convention (the stroke ends).
  [[nodiscard]] exc::core::JointLimits joint_limits() const noexcept;

  [[nodiscard]] std::array<double, kJoints> theta() const noexcept;
  [[nodiscard]] std::array<double, kJoints> omega() const noexcept;
  /// Specific force (acceleration minus gravity) at inclinometer site `sensor`, in the site
  /// frame: x = the sensor's in-plane axis, y = out of the arm plane, z = its normal [m/s^2].
  /// Bit for bit what a MuJoCo 2.2 accelerometer sensor at the site reads, in the state the last
  /// step() started from (as mj_step's sensor stage had it); after set_pose(), at that pose.
  [[nodiscard]] std::array<double, 3> specific_force(int sensor) const noexcept;
  /// What the sensor's accelerometer would read at rest in its present orientation: gravity
  /// (+9.81 m/s^2 up) expressed in the site frame. The reference a gyro-aided sensor tracks.
  [[nodiscard]] std::array<double, 3> static_specific_force(int sensor) const noexcept;
  /// World position (x, z) of a body's frame origin, expressed in S0 [m]: 0 boom (C), 1 stick (F),
  /// 2 bucket (G), 3 the bucket tip site.
  [[nodiscard]] std::array<double, 2> frame_origin_s0(int which) const noexcept;
  /// MuJoCo's tendon lengths for the boom and stick cylinders [m] (joint 0 or 1).
  [[nodiscard]] double tendon_length(int joint) const noexcept;

  [[nodiscard]] Truth truth() const noexcept;
  /// The earthmoving soil (surface, bucket load, grade deviation); nullptr unless soil.model is
  /// earthmoving. The mutable form is for tests and benches that prepare a surface.
  [[nodiscard]] const Soil* soil() const noexcept { return soil_.get(); }
  [[nodiscard]] Soil* soil() noexcept { return soil_.get(); }
  /// Back to the initial surface with an empty bucket (and the bucket's own mass).
  void reset_soil() noexcept;
  /// The true kinematic parameters in the convention of arm_model.hpp: l1, l2 from the pins, the
  /// effective alphas (mounting offsets with the sensor biases folded in, so that noise-free
  /// readings satisfy Eq. (1) exactly), the tip radius and bucket floor angle.
  [[nodiscard]] exc::core::ArmParameters true_arm_parameters() const noexcept;

  /// The model with its visual geoms (generate_mjcf(..., true)); model() is the same without them.
  [[nodiscard]] const std::string& mjcf() const noexcept { return mjcf_; }
  [[nodiscard]] const mjModel_* model() const noexcept { return m_; }
  [[nodiscard]] const mjData_* data() const noexcept { return d_; }

 private:
  void cylinder_kinematics(std::array<double, kJoints>& len, std::array<double, kJoints>& vel,
                           std::array<double, kJoints>& arm) const noexcept;
  void apply_soil() noexcept;
  void apply_tip_soil() noexcept;
  void apply_earthmoving_soil() noexcept;
  void set_bucket_load(double kg) noexcept;
  void measure_specific_forces() noexcept;

  PlantConfig cfg_;
  JointRanges ranges_;
  Hydraulics hyd_;
  std::string mjcf_;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  std::int64_t time_ns_ = 0;
  std::int64_t step_ns_ = 1'000'000;
  std::array<std::array<double, 3>, kSensors> specific_force_{};  ///< at the last step's start
  std::array<int, kSensors> sensor_site_{};
  int tip_site_ = -1;
  int bucket_body_ = -1;
  std::array<double, 2> soil_force_{};
  double tip_depth_ = 0.0;
  std::unique_ptr<Soil> soil_;
  double bucket_mass_kg_ = 0.0;  ///< the empty bucket (MuJoCo's body_mass is this + the load)
  std::array<double, 3> bucket_ipos_{};
  double bucket_inertia_ = 0.0;
  double applied_load_kg_ = -1.0;  ///< load last written into the model
  Vec2 link_local_{};              ///< bucket_link_local(geometry), once
};

}  // namespace exc::sim
