#include "exc/core/joint_kalman.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "exc/core/machine_config.hpp"

namespace exc::core {
namespace {

constexpr double kPi = std::numbers::pi;
// State layout: (theta, omega, k) of joint j at 3 j, 3 j + 1, 3 j + 2; the cab angle last.
constexpr int th(int j) noexcept {
  return 3 * j;
}
constexpr int om(int j) noexcept {
  return 3 * j + 1;
}
constexpr int gn(int j) noexcept {
  return 3 * j + 2;
}
constexpr int kCab = 9;
constexpr double kMaxArtefactRad = 1.0;  // the bound on a predicted artefact [rad]
constexpr double kMaxSubstepS = 0.005;   // the valve chain's sub-step: well below its 50-150 ms lag

bool finite_pos(double x) noexcept {
  return std::isfinite(x) && x > 0.0;
}

// Which joints the absolute angle of sensor i's link turns with (Eq. 1 solved for phi).
Eigen::Vector3d link_coefficients(int sensor) noexcept {
  switch (sensor) {
    case kBoomSensor:
      return {1.0, 0.0, 0.0};
    case kStickSensor:
      return {1.0, 1.0, 0.0};
    case kBucketSensor:
      return {1.0, 1.0, -1.0};
    default:
      return {0.0, 0.0, 0.0};
  }
}

double link_offset(const ArmParameters& a, int sensor) noexcept {
  switch (sensor) {
    case kBoomSensor:
      return a.alpha1_rad;
    case kStickSensor:
      return -kPi - a.alpha2_rad;
    case kBucketSensor:
      return -kPi + a.alpha3_rad;
    default:
      return 0.0;
  }
}

// The absolute direction of each link in S0 tilted by the cab (the link sensor's angle without its
// mounting offset), from the joint angles and the cab angle.
std::array<double, 3> link_directions(const Eigen::Vector3d& theta, double cab) noexcept {
  return {theta[0] + cab, theta[0] + theta[1] - kPi + cab, theta[0] + theta[1] - theta[2] - kPi + cab};
}

}  // namespace

double artefact_reading(int sensor, const std::array<double, 3>& dir, const std::array<double, 3>& rate,
                        const std::array<double, 3>& accel, double l1_m, double l2_m,
                        const Eigen::Vector2d& lever_m) noexcept {
  constexpr double kG = 9.81;
  if (sensor < 0 || sensor > 2) return 0.0;
  // d^2/dt^2 [R(psi) r] = R(psi) (psi'' J r - psi'^2 r), J the quarter turn towards +z: each link
  // below the sensor's carries the next pin round its own pin, the sensor's own link its site.
  double ax = 0.0, az = 0.0;
  const auto add = [&](std::size_t m, double rx, double rz) {
    const double c = std::cos(dir[m]), s = std::sin(dir[m]);
    const double w2 = rate[m] * rate[m], al = accel[m];
    const double lx = -al * rz - w2 * rx;  // in the link's frame
    const double lz = al * rx - w2 * rz;
    ax += c * lx - s * lz;
    az += s * lx + c * lz;
  };
  const std::array<double, 2> len{l1_m, l2_m};
  for (int m = 0; m < sensor; ++m) add(static_cast<std::size_t>(m), len[static_cast<std::size_t>(m)], 0.0);
  add(static_cast<std::size_t>(sensor), lever_m.x(), lever_m.y());
  return std::atan2(ax, kG + az);
}

const char* validate(const JointKalmanConfig& c) noexcept {
  for (const ValveDynamics& v : c.valve) {
    if (!(std::isfinite(v.dead_time_s) && v.dead_time_s >= 0.0 && v.dead_time_s <= 0.3)) {
      return "joint kalman: valve dead_time_s must be in [0, 0.3] s";
    }
    if (!finite_pos(v.lag_s)) return "joint kalman: valve lag_s must be > 0";
  }
  if (!(std::isfinite(c.sensor_delay_s) && c.sensor_delay_s >= 0.0 && c.sensor_delay_s <= 0.1)) {
    return "joint kalman: sensor_delay_s must be in [0, 0.1] s";
  }
  if (!finite_pos(c.angle_noise_rad) || !finite_pos(c.rate_noise_rad_s)) {
    return "joint kalman: measurement noises must be > 0";
  }
  for (double tau : c.model_time_constant_s) {
    if (!finite_pos(tau)) return "joint kalman: model_time_constant_s must be > 0";
  }
  if (!finite_pos(c.accel_noise) || !finite_pos(c.gain_noise) || !finite_pos(c.cab_noise)) {
    return "joint kalman: process noises must be > 0";
  }
  if (!(finite_pos(c.gain_min) && std::isfinite(c.gain_max) && c.gain_min <= 1.0 && c.gain_max >= 1.0)) {
    return "joint kalman: gain bounds need 0 < gain_min <= 1 <= gain_max";
  }
  if (!finite_pos(c.max_sample_age_s)) return "joint kalman: max_sample_age_s must be > 0";
  if (!finite_pos(c.misreading_time_s)) return "joint kalman: misreading_time_s must be > 0";
  if (!(c.accelerometer_crossover_hz >= 0.0 && c.accelerometer_crossover_hz <= 10.0))
    return "joint kalman: accelerometer_crossover_hz must be in [0, 10]";
  if (!finite_pos(c.max_omega_rad_s)) return "joint kalman: max_omega_rad_s must be > 0";
  if (!finite_pos(c.artefact_scale)) return "joint kalman: artefact_scale must be > 0";
  if (!finite_pos(c.artefact_accel_filter_s)) return "joint kalman: artefact_accel_filter_s must be > 0";
  for (const Eigen::Vector2d& r : c.lever_m) {
    // NaN is "not known" (the default); anything else must be a plausible place on a link.
    if ((std::isfinite(r.x()) && std::abs(r.x()) > 20.0) ||
        (std::isfinite(r.y()) && std::abs(r.y()) > 20.0) || std::isinf(r.x()) || std::isinf(r.y())) {
      return "joint kalman: lever_m must be within 20 m of its link's pin";
    }
  }
  return nullptr;
}

JointKalmanConfig joint_kalman_config(const MachineConfig& m,
                                      const std::array<ValveDynamics, 3>& valve) noexcept {
  JointKalmanConfig c;
  c.arm = m.arm;
  c.models = m.joint_model;
  c.valve = valve;
  // Tuned on commissioned machine files of ze205e, xe75d, family:7 and family:11 (exc-bench
  // estimator, docs/CONTROL.md): omega follows the joint model within 50 ms instead of 10 ms, with
  // half the acceleration noise, so a joint model that is off (its fitted omega_m(theta), the
  // hysteresis it ignores, the pump's flow sharing) bends the estimate less.
  // The bucket, the lightest joint on the smallest oil columns, follows its valve faster than boom
  // and stick: 30 ms there cut its lag from 30 to 23 ms on ze205e with its RMS error no worse on
  // any of the four plants, where 30 ms on the boom would cost it 0.002-0.004 rad/s.
  c.model_time_constant_s = {0.05, 0.05, 0.03};
  // The noise figures are the machine file's (velocity_estimate.noise: 0.5 and 2.5e-4 rad unless a
  // derivation from the sensor's noise and the joint model's error wrote others).
  c.accel_noise = m.velocity_estimate.accel_noise;
  c.angle_noise_rad = m.velocity_estimate.angle_noise_rad;
  // Angular-rate samples (ARI, where the machine file says a sensor sends them), tuned on the truth
  // of family:7 and family:11 (exc-bench estimator, docs/CONTROL.md): 0.003 rad/s beat 0.01 and
  // 0.03 on every joint but one (family:7's stick, 0.0380 against 0.0378). The plant's gyro noise
  // after its filter is a tenth of that; what the figure stands for is the rate's own error in
  // the strikes (its output filter attenuates the 10-20 Hz ringing). accel_noise stays 0.5 with
  // rates: 0.25 helped boom and standstill but cost the bucket, 1.5 cost every joint.
  c.rate_noise_rad_s = 0.003;
  for (std::size_t i = 0; i < 4; ++i)
    c.accelerometer[i] = m.sensors.sensor[i].model == SensorModel::kAccelerometer;
  c.misreading_time_s = m.safety.misreading_time_s;
  // The cap presumes a joint model that carries the moving arm: the identified one. While the sweeps
  // identify it (a nominal joint model) the readings must lead, as before.
  if (m.provenance.joint_model.source != "nominal")
    c.accelerometer_crossover_hz = m.velocity_estimate.accelerometer_crossover_hz;
  c.max_omega_rad_s = m.safety.max_sensor_rate_rad_s;
  return c;
}

JointKalman::JointKalman(const JointKalmanConfig& c) noexcept
    : c_(c),
      ok_(validate(c) == nullptr),
      delay_ns_(ok_ ? static_cast<std::int64_t>(c.sensor_delay_s * 1e9) : 0) {
  const std::array<double, 3> half{0.5 * c.arm.l1_m, 0.5 * c.arm.l2_m, 0.5 * c.arm.bucket_tip_m};
  for (std::size_t k = 0; k < 3; ++k) {
    const Eigen::Vector2d& r = c.lever_m[k];
    lever_[k] = std::isfinite(r.x()) && std::isfinite(r.y()) ? r : Eigen::Vector2d(half[k], 0.0);
  }
  reset();
}

void JointKalman::reset() noexcept {
  x_.setZero();
  p_.setZero();
  spool_ = {0.0, 0.0, 0.0};
  model_speed_ = {0.0, 0.0, 0.0};
  model_accel_ = {0.0, 0.0, 0.0};
  fast_accel_ = {0.0, 0.0, 0.0};
  open_omega_ = {0.0, 0.0, 0.0};
  artefact_rad_ = {0.0, 0.0, 0.0};
  last_accel_ns_ = {0, 0, 0};
  excess_since_ns_ = {0, 0, 0};
  in_excess_ = {false, false, false};
  driven_ns_ = 0;
  driven_ = false;
  t_ns_ = 0;
  initialised_ = false;
  queued_ = 0;
  cmd_head_ = 0;
  cmd_count_ = 0;
  seen_ = {false, false, false, false};
  newest_sample_ns_ = {0, 0, 0, 0};
  out_ = JointKalmanState{};
}

void JointKalman::add_sample(Sensor s, const SensorSample& sample) noexcept {
  if (sample.error || !std::isfinite(sample.phi_rad) || s >= kSensorCount) return;
  newest_sample_ns_[s] = std::max(newest_sample_ns_[s], sample.time_ns);
  if (!initialised_) {
    first_phi_[s] = sample.phi_rad;
    first_time_[s] = sample.time_ns;
    seen_[s] = true;
    return;
  }
  if (queued_ >= kQueueCapacity) return;  // more than a cycle's worth: the newest wait is dropped
  // The reading shows the angle sensor_delay_s before its stamp: it is applied at that instant.
  queue_[static_cast<std::size_t>(queued_++)] = Pending{sample.time_ns - delay_ns_, sample.phi_rad, s, false};
}

void JointKalman::add_rate_sample(Sensor s, double rate_rad_s, std::int64_t time_ns) noexcept {
  if (!initialised_ || !std::isfinite(rate_rad_s) || s >= kCabSensor || queued_ >= kQueueCapacity) return;
  queue_[static_cast<std::size_t>(queued_++)] = Pending{time_ns - delay_ns_, rate_rad_s, s, true};
}

void JointKalman::command(const std::array<double, 3>& duty, std::int64_t time_ns) noexcept {
  Command& c = commands_[static_cast<std::size_t>(cmd_head_)];
  c.time_ns = time_ns;
  for (std::size_t j = 0; j < 3; ++j) {
    c.duty[j] = std::isfinite(duty[j]) ? std::clamp(duty[j], -1.0, 1.0) : 0.0;
    const JointModel& m = c_.models[j];
    if (std::abs(c.duty[j]) > (c.duty[j] > 0.0 ? m.positive.deadzone : m.negative.deadzone)) {
      driven_ns_ = std::max(driven_ns_, time_ns);
      driven_ = true;
    }
  }
  cmd_head_ = (cmd_head_ + 1) % kCommandCapacity;
  cmd_count_ = std::min(cmd_count_ + 1, kCommandCapacity);
}

double JointKalman::duty_at(std::int64_t t_ns, std::size_t joint) const noexcept {
  // Newest first: the dead time reaches a few commands back.
  int idx = cmd_head_;
  for (int i = 0; i < cmd_count_; ++i) {
    idx = idx == 0 ? kCommandCapacity - 1 : idx - 1;
    const Command& c = commands_[static_cast<std::size_t>(idx)];
    if (c.time_ns <= t_ns) return c.duty[joint];
  }
  return 0.0;
}

void JointKalman::initialise() noexcept {
  SensorAngles phi;
  std::int64_t newest = first_time_[0];
  for (int i = 0; i < kSensorCount; ++i) {
    phi[i] = first_phi_[static_cast<std::size_t>(i)];
    newest = std::max(newest, first_time_[static_cast<std::size_t>(i)]);
  }
  const JointVector theta = joint_angles_from_sensors(c_.arm, phi);  // Eq. (1)
  x_.setZero();
  p_.setZero();
  for (int j = 0; j < 3; ++j) {
    x_[th(j)] = theta[j];
    x_[gn(j)] = 1.0;
    p_(th(j), th(j)) = 1e-4;
    p_(om(j), om(j)) = 0.25;
    p_(gn(j), gn(j)) = 0.04;
  }
  x_[kCab] = phi[3];
  p_(kCab, kCab) = 1e-4;
  t_ns_ = newest;
  initialised_ = true;
}

void JointKalman::propagate(Vec& x, std::array<double, 3>& spool, std::int64_t from_ns, std::int64_t to_ns,
                            std::array<double, 3>* speed) const noexcept {
  double dt = static_cast<double>(to_ns - from_ns) * 1e-9;
  if (!(dt > 0.0)) return;
  dt = std::min(dt, 0.2);  // after a long gap the covariance, not the model, carries the truth
  const int n = std::max(1, static_cast<int>(std::ceil(dt / kMaxSubstepS)));
  const double h = dt / n;
  for (int j = 0; j < 3; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double a = 1.0 - std::exp(-h / c_.model_time_constant_s[k]);
    const ValveDynamics& v = c_.valve[k];
    const double b = 1.0 - std::exp(-h / v.lag_s);
    const auto dead_ns = static_cast<std::int64_t>(v.dead_time_s * 1e9);
    double w = x[om(j)];
    double theta = x[th(j)];
    const double gain = x[gn(j)];
    double m = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto t_i = from_ns + static_cast<std::int64_t>((i + 0.5) * h * 1e9);
      spool[k] += b * (duty_at(t_i - dead_ns, k) - spool[k]);    // the spool's lag behind the delayed command
      m = c_.models[k].velocity(theta + 0.5 * h * w, spool[k]);  // Eq. (9) at the spool's opening
      const double w_next = w + a * (gain * m - w);
      theta += 0.5 * h * (w + w_next);  // trapezoid over the sub-step
      w = w_next;
    }
    x[th(j)] = theta;
    x[om(j)] = w;
    if (speed != nullptr) (*speed)[k] = m;
  }
}

void JointKalman::propagate_covariance(const Vec& x, double dt) noexcept {
  if (!(dt > 0.0)) return;
  dt = std::min(dt, 0.2);
  // Per joint: theta' = theta + dt (1 - a/2) omega + dt a m k / 2, omega' = (1 - a) omega + a m k,
  // k' = k (the model speed's own dependence on theta is neglected: omega_m varies slowly).
  // F_j = [1 f01 f02; 0 f11 f12; 0 0 1]: its non-trivial entries per joint.
  struct Block {
    double f01, f02, f11, f12;
  };
  std::array<Block, 3> f{};
  for (std::size_t j = 0; j < 3; ++j) {
    const double m = model_speed_[j];
    const double a = 1.0 - std::exp(-dt / c_.model_time_constant_s[j]);
    f[j] = Block{dt * (1.0 - 0.5 * a), 0.5 * dt * a * m, 1.0 - a, a * m};
  }
  // F P F^T: F is block diagonal, so the block of joints (i, j) is F_i P_ij F_j^T and the cab's
  // column F_i P_ic. Left multiplication by F_i mixes rows 0 and 1 of a block with the rows below
  // them, right multiplication by F_j^T the columns: twelve multiply-adds per row or column pass,
  // no dense 10x10 product (and no 3x3 one through Eigen's generic kernels, which the profile
  // showed not inlined).
  const auto left = [](const Block& b, double* r0, double* r1, const double* r2, int n, int stride) {
    for (int c = 0; c < n; ++c) {
      const int o = c * stride;
      r0[o] = r0[o] + b.f01 * r1[o] + b.f02 * r2[o];
      r1[o] = b.f11 * r1[o] + b.f12 * r2[o];
    }
  };
  double* pd = p_.data();        // column-major: p_(r, c) = pd[r + 10 c]
  for (int i = 0; i < 3; ++i) {  // rows of joint i: P <- F P (every column, the cab's too)
    left(f[static_cast<std::size_t>(i)], pd + th(i), pd + om(i), pd + gn(i), kStates, kStates);
  }
  for (int j = 0; j < 3; ++j) {  // columns of joint j: (F P) <- (F P) F^T
    left(f[static_cast<std::size_t>(j)], pd + kStates * th(j), pd + kStates * om(j), pd + kStates * gn(j),
         kStates, 1);
  }
  for (int c = 1; c < kStates; ++c) {  // the two passes round differently on each side: mirror
    for (int r = 0; r < c; ++r) p_(c, r) = p_(r, c);
  }
  (void)x;
  const double qa = c_.accel_noise * c_.accel_noise;
  for (int j = 0; j < 3; ++j) {
    // White acceleration noise on omega (the model's error), integrated into theta.
    p_(th(j), th(j)) += qa * dt * dt * dt / 3.0;
    p_(th(j), om(j)) += qa * dt * dt / 2.0;
    p_(om(j), th(j)) += qa * dt * dt / 2.0;
    p_(om(j), om(j)) += qa * dt;
    p_(gn(j), gn(j)) += c_.gain_noise * c_.gain_noise * dt;
  }
  p_(kCab, kCab) += c_.cab_noise * c_.cab_noise * dt;
  // k is unobservable while a joint stands still: keep its uncertainty within the gain range.
  const double kmax = (c_.gain_max - c_.gain_min) * (c_.gain_max - c_.gain_min);
  for (int j = 0; j < 3; ++j) {
    const double pk = p_(gn(j), gn(j));
    if (pk > kmax) {
      const double r = std::sqrt(kmax / pk);
      p_.row(gn(j)) *= r;
      p_.col(gn(j)) *= r;
    }
  }
}

void JointKalman::note_artefact(double dt) noexcept {
  // The acceleration an accelerometer sensor's site sees, from the model's joint accelerations and
  // rates, with levers from the arm's lengths (where on its link the sensor sits is not in the
  // machine file: the levers are the far end of each link's share, an upper estimate): the boom
  // sensor half the boom; the stick sensor the boom, and half the stick; the bucket sensor boom and
  // stick, and half the pin-to-tip. Tangential |alpha| r and centripetal omega^2 r, over g: the
  // tilt error it reads. It is held with a decay (the sensor's filter and the arm's ringing carry
  // it past the acceleration).
  constexpr double kG = 9.81;
  const double l1 = c_.arm.l1_m, l2 = c_.arm.l2_m, tip = c_.arm.bucket_tip_m;
  const std::array<std::array<double, 3>, 3> lever{
      {{0.5 * l1, 0.0, 0.0}, {l1, 0.5 * l2, 0.0}, {l1 + l2, l2, 0.5 * tip}}};
  const double keep = std::exp(-dt / c_.artefact_decay_s);
  for (std::size_t k = 0; k < 3; ++k) {
    double a = 0.0;
    for (std::size_t j = 0; j < 3; ++j) {
      const double w = x_[om(static_cast<int>(j))];
      a += lever[k][j] * (std::abs(model_accel_[j]) + w * w);
    }
    artefact_rad_[k] = std::max(c_.artefact_scale * a / kG, artefact_rad_[k] * keep);
  }
}

void JointKalman::correct(const Pending& s) noexcept {
  const double age_meas = static_cast<double>(t_ns_ - s.time_ns) * 1e-9;
  if (!(age_meas >= 0.0 && age_meas <= c_.max_sample_age_s)) return;  // too old
  const Eigen::Vector3d g = link_coefficients(s.sensor);
  // The measurement row touches the joints the link turns with (theta, and omega through the
  // back-extrapolation) and the cab: h x = sum_j g_j (theta_j - age omega_j) + c.
  Vec hrow = Vec::Zero();
  const double qa = c_.accel_noise * c_.accel_noise;
  double r = 0.0;
  if (!s.rate) {
    const double age = age_meas;  // a late sample: back-extrapolated from the filter's time
    for (int j = 0; j < 3; ++j) {
      hrow[th(j)] = g[j];
      hrow[om(j)] = -age * g[j];
    }
    hrow[kCab] = 1.0;
    r = c_.angle_noise_rad * c_.angle_noise_rad + g.squaredNorm() * qa * age * age * age / 3.0;
  } else {
    for (int j = 0; j < 3; ++j) hrow[om(j)] = g[j];
    r = c_.rate_noise_rad_s * c_.rate_noise_rad_s + g.squaredNorm() * qa * age_meas;
  }
  double predicted = hrow.dot(x_) + (s.rate ? 0.0 : link_offset(c_.arm, s.sensor));
  const bool accel_only = !s.rate && s.sensor < kCabSensor && c_.accelerometer[s.sensor];
  if (accel_only && c_.predict_artefact) {
    // The reading is the link's direction plus the tilt its site's acceleration gives the specific
    // force (artefact_reading): the joints' rates and accelerations below the sensor, from the
    // valve model's open-loop motion (update), chained through the links. It is an input of the
    // measurement, not a state function in h: it must not depend on what the correction moves.
    const Eigen::Vector3d theta(x_[th(0)], x_[th(1)], x_[th(2)]);
    const std::array<double, 3> dir = link_directions(theta, x_[kCab]);
    std::array<double, 3> rate{}, accel{};
    for (std::size_t m = 0; m < 3; ++m) {
      const Eigen::Vector3d gm = link_coefficients(static_cast<int>(m));
      for (std::size_t j = 0; j < 3; ++j) {
        rate[m] += gm[static_cast<int>(j)] * open_omega_[j];
        accel[m] += gm[static_cast<int>(j)] * fast_accel_[j];
      }
    }
    // Bounded: the valve model's motion is an input here, and a model far off (a nominal file)
    // must not move the reading's mean by more than the largest artefact a plain accelerometer
    // shows on these arms in a hard reversal (docs/SENSORS.md).
    predicted += std::clamp(artefact_reading(s.sensor, dir, rate, accel, c_.arm.l1_m, c_.arm.l2_m,
                                             lever_[static_cast<std::size_t>(s.sensor)]),
                            -kMaxArtefactRad, kMaxArtefactRad);
  }
  double residual = s.value - predicted;
  if (!s.rate && std::abs(residual) > kPi) residual = std::remainder(residual, 2.0 * kPi);  // the +-pi seam
  // P h over h's non-zeros only (the link's joints and the cab).
  Vec ph = p_.col(kCab) * hrow[kCab];
  for (int k = 0; k < kCab; ++k) {
    if (hrow[k] != 0.0) ph.noalias() += p_.col(k) * hrow[k];
  }
  const double hph = hrow.dot(ph);  // the reading's variance the state alone gives
  double sv = hph + r;
  if (!(sv > 0.0) || !std::isfinite(residual)) return;
  if (accel_only) {
    // An accelerometer-only sensor: the artefact the model's motion predicts, and a residual beyond
    // what that and the filter's spread explain, are variance, not angle (JointKalmanConfig).
    // Past either bound (a still arm, an excess that outlasts a misreading) the reading is the
    // angle (JointKalmanConfig::accelerometer).
    const auto i = static_cast<std::size_t>(s.sensor);
    const auto window_ns = static_cast<std::int64_t>(c_.misreading_time_s * 1e9);
    const bool dynamic = driven_ && s.time_ns - driven_ns_ <= window_ns;
    if (dynamic) {
      const double art = artefact_rad_[i];
      sv += art * art;
    }
    const double excess = residual * residual - 9.0 * sv;
    if (excess > 0.0) {
      if (!in_excess_[i]) {
        in_excess_[i] = true;
        excess_since_ns_[i] = s.time_ns;
      }
      const bool transient = s.time_ns - excess_since_ns_[i] <= window_ns;
      if (dynamic && transient) sv += c_.misreading_weight * excess;
    } else {
      in_excess_[i] = false;
    }
    // The crossover cap (JointKalmanConfig::accelerometer_crossover_hz): h P h' / sv is the share of
    // the residual this sample moves the estimate's reading by; keep it below one step of a
    // first-order filter of corner f. Scaling sv scales the whole correction (theta, omega, k, c) and
    // the covariance's reduction alike, so P keeps saying how little the readings told.
    const double dt_s = std::clamp(static_cast<double>(s.time_ns - last_accel_ns_[i]) * 1e-9, 0.0, 0.1);
    last_accel_ns_[i] = s.time_ns;
    if (dynamic && c_.accelerometer_crossover_hz > 0.0) {
      const double share = 1.0 - std::exp(-2.0 * kPi * c_.accelerometer_crossover_hz * dt_s);
      if (hph > 0.0 && share > 0.0) sv = std::max(sv, hph / share);
    }
  }
  // P - ph ph^T / s is symmetric by construction: no re-symmetrising.
  x_.noalias() += (residual / sv) * ph;
  p_.noalias() -= (1.0 / sv) * ph * ph.transpose();
  for (int j = 0; j < 3; ++j) {
    x_[gn(j)] = std::clamp(x_[gn(j)], c_.gain_min, c_.gain_max);
    x_[om(j)] = std::clamp(x_[om(j)], -c_.max_omega_rad_s, c_.max_omega_rad_s);
  }
}

void JointKalman::publish(std::int64_t now_ns, const Vec& x) noexcept {
  out_.time_ns = now_ns;
  out_.valid = initialised_;
  for (int j = 0; j < 3; ++j) {
    out_.theta[j] = x[th(j)];
    out_.omega[j] = x[om(j)];
    out_.gain[j] = x[gn(j)];
    out_.theta_std[j] = std::sqrt(std::max(0.0, p_(th(j), th(j))));
    out_.omega_std[j] = std::sqrt(std::max(0.0, p_(om(j), om(j))));
  }
  out_.cab_rad = x[kCab];
}

const JointKalmanState& JointKalman::update(std::int64_t now_ns) noexcept {
  if (!ok_) {
    out_ = JointKalmanState{};
    return out_;
  }
  if (!initialised_) {
    if (seen_[0] && seen_[1] && seen_[2] && seen_[3]) initialise();
    if (!initialised_) {
      out_.time_ns = now_ns;
      return out_;
    }
  }
  // Samples in time order (insertion sort: a handful); each one newer than the filter's time is
  // applied at its own stamp, an older one (a late arrival) back-extrapolated from it.
  for (int i = 1; i < queued_; ++i) {
    const Pending v = queue_[static_cast<std::size_t>(i)];
    auto k = static_cast<std::size_t>(i);  // the slot v goes to
    for (; k > 0 && queue_[k - 1].time_ns > v.time_ns; --k) queue_[k] = queue_[k - 1];
    queue_[k] = v;
  }
  for (int i = 0; i < queued_; ++i) {
    const Pending& s = queue_[static_cast<std::size_t>(i)];
    if (s.time_ns > now_ns) continue;  // stamped in the future: not believable
    if (s.time_ns > t_ns_) {
      const double dt = static_cast<double>(s.time_ns - t_ns_) * 1e-9;
      propagate_covariance(x_, dt);
      std::array<double, 3> before{};
      for (std::size_t j = 0; j < 3; ++j) before[j] = x_[om(static_cast<int>(j))];
      propagate(x_, spool_, t_ns_, s.time_ns, &model_speed_);
      // The joints' acceleration as the sensors can feel it: the change of the filter's own omega
      // (which follows Eq. (9) through the flow's lag, not the step of m_j a spool crossing its
      // dead zone gives), averaged over artefact_decay_s like the sensor's filter and the oil
      // columns average it. Differenced over the 2-3 ms between two sensors' samples, m_j's steps
      // read as tens of rad/s^2 whenever the velocity stage dithers at the dead-zone edge, and the
      // predicted artefact then discounted every reading of a slow line.
      const double f = 1.0 - std::exp(-dt / c_.artefact_decay_s);
      for (std::size_t j = 0; j < 3; ++j)
        model_accel_[j] += f * ((x_[om(static_cast<int>(j))] - before[j]) / dt - model_accel_[j]);
      // The motion the artefact is predicted from: the valve model's own, open loop (m_j through
      // the flow's lag), neither the corrected omega nor the learnt gain k. Taken from the
      // corrected state, a residual that moved omega changed the predicted artefact, which changed
      // the residual: on family:4 that loop ran the estimate off by thousands of degrees within the
      // first calibration pose. Through k it closed again, slower: on the synthetic swinging arm
      // (PredictingTheArtefactFromAKnownLeverRemovesIt) the predicted accelerations then rang at
      // several rad/s^2 within a second, 0.39 rad of angle error against 0.0025 without k.
      const double ff = 1.0 - std::exp(-dt / c_.artefact_accel_filter_s);
      for (std::size_t j = 0; j < 3; ++j) {
        const double a = 1.0 - std::exp(-dt / c_.model_time_constant_s[j]);
        const double target = model_speed_[j];
        const double next = open_omega_[j] + a * (target - open_omega_[j]);
        fast_accel_[j] += ff * ((next - open_omega_[j]) / dt - fast_accel_[j]);
        open_omega_[j] = next;
      }
      note_artefact(dt);
      t_ns_ = s.time_ns;
    }
    correct(s);
  }
  queued_ = 0;
  // Without samples the filter's own time still follows the loop, a bounded age behind it.
  const auto max_age_ns = static_cast<std::int64_t>(c_.max_sample_age_s * 1e9);
  if (now_ns - t_ns_ > max_age_ns) {
    propagate_covariance(x_, static_cast<double>(now_ns - max_age_ns - t_ns_) * 1e-9);
    propagate(x_, spool_, t_ns_, now_ns - max_age_ns, &model_speed_);
    t_ns_ = now_ns - max_age_ns;
  }
  // The output is the state carried forward to now (a copy: the filter stays at its newest sample).
  Vec x = x_;
  std::array<double, 3> spool = spool_;
  propagate(x, spool, t_ns_, now_ns);
  publish(now_ns, x);
  return out_;
}

}  // namespace exc::core
