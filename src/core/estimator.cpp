#include "exc/core/estimator.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace exc::core {

const char* to_string(SensorHealth h) noexcept {
  switch (h) {
    case SensorHealth::kOk:
      return "ok";
    case SensorHealth::kNeverSeen:
      return "no frame received yet";
    case SensorHealth::kStale:
      return "stale: no frame for 2.5 periods";
    case SensorHealth::kFrozen:
      return "frozen: value unchanged while the joint moves";
    case SensorHealth::kJump:
      return "implausible jump or rate";
    case SensorHealth::kError:
      return "sensor reports error / not available";
    case SensorHealth::kRateStale:
      return "stale: no angular-rate frame for 2.5 periods";
  }
  return "unknown";
}

Estimator::Estimator(const EstimatorConfig& config) noexcept : config_(config) {
  reset();
}

void Estimator::reset() noexcept {
  for (Channel& c : ch_) {
    c = Channel{};
    c.window = SlopeWindow(config_.velocity_window, static_cast<std::int64_t>(config_.sensor_period_s * 1e9 *
                                                                              (config_.velocity_window + 2)));
  }
  state_ = EstimatedState{};
}

void Estimator::add_sample(Sensor s, const SensorSample& sample) noexcept {
  Channel& c = ch_[s];
  if (sample.error || !std::isfinite(sample.phi_rad)) {
    c.error = true;
    return;
  }
  c.error = false;
  // Inclinometers report (-180, 180] degrees: a link pointing backwards (a curled bucket) crosses
  // the +-pi seam. Unwrap against the previous sample so steps, slopes and Eq. (1) see a
  // continuous angle (Eq. (1) wraps its results itself).
  double phi = sample.phi_rad;
  if (c.seen) {
    phi = c.last_phi + std::remainder(sample.phi_rad - c.last_phi, 2.0 * std::numbers::pi);
    if (std::abs(phi - c.last_phi) > config_.max_jump_rad) c.jumped = true;
    if (phi != c.last_phi) c.changed_time_ns = sample.time_ns;
  } else {
    c.changed_time_ns = sample.time_ns;
    c.first_receive_ns = sample.receive_time_ns != 0 ? sample.receive_time_ns : sample.time_ns;
  }
  c.seen = true;
  c.last_phi = phi;
  c.last_time_ns = sample.time_ns;
  c.last_receive_ns = sample.receive_time_ns != 0 ? sample.receive_time_ns : sample.time_ns;
  c.window.push(phi, sample.time_ns);
}

bool Estimator::add_rate_sample(Sensor s, const RateSample& sample) noexcept {
  if (s >= kSensorCount || !config_.rate_frames[s]) return false;
  Channel& c = ch_[s];
  // The same bound as the angles' fitted slope (update()): a link turns with the sum of the
  // joints inboard of it. A rate beyond it is the same fault as an implausible angle step.
  const double max_rate = config_.max_rate_rad_s * (s < kCabSensor ? s + 1 : 1);
  if (!(std::abs(sample.rate_rad_s) <= max_rate)) {
    c.jumped = true;
    return false;
  }
  c.rate_seen = true;
  c.rate_receive_ns = sample.receive_time_ns != 0 ? sample.receive_time_ns : sample.time_ns;
  return true;
}

bool Estimator::dynamic(const Channel& c, int i, std::int64_t now_ns,
                        std::int64_t misreading_ns) const noexcept {
  return config_.accelerometer[static_cast<std::size_t>(i)] && c.moved &&
         now_ns - c.moved_ns <= misreading_ns;
}

bool Estimator::jump_fault(Channel& c, int i, std::int64_t now_ns, bool arm_moving, bool excess, double phi,
                           std::int64_t misreading_ns) noexcept {
  if (arm_moving) {
    c.moved = true;
    c.moved_ns = now_ns;
  }
  if (!dynamic(c, i, now_ns, misreading_ns)) {
    // A fused sensor, the cab, or an accelerometer sensor on a link that has been still for
    // misreading_time_s: its reading is the tilt, so an excess is a fault at once. An episode
    // still open is judged by where the reading landed.
    bool fault = excess;
    if (c.episode && !excess) fault = landed_too_far(c, i, now_ns, phi);
    c.episode = false;
    c.excess_since_ns = 0;
    if (!fault) {
      c.good_phi = phi;
      c.good_ns = now_ns;
      c.have_good = true;
    }
    return fault;
  }
  if (excess) {
    if (!c.episode) {
      c.episode = true;
      if (!c.have_good) {  // no plausible reading yet: the episode starts from this one
        c.good_phi = phi;
        c.good_ns = now_ns;
        c.have_good = true;
      }
    }
    if (c.excess_since_ns == 0) c.excess_since_ns = now_ns;
    c.plausible_since_ns = 0;
    // A misreading follows the site's acceleration, which a moving arm does not hold for long; a
    // sensor that keeps stepping or racing is broken.
    return now_ns - c.excess_since_ns > misreading_ns;
  }
  c.excess_since_ns = 0;
  if (c.episode) {
    if (c.plausible_since_ns == 0) c.plausible_since_ns = now_ns;
    // Closed once plausible for a quarter of the window: the swing of a misreading turns round
    // within a few frames (its slope passes through zero at the peak), so one plausible update
    // is no end of it.
    if (now_ns - c.plausible_since_ns < misreading_ns / 4) return false;
    c.episode = false;
    if (landed_too_far(c, i, now_ns, phi)) return true;
  }
  c.good_phi = phi;
  c.good_ns = now_ns;
  c.have_good = true;
  return false;
}

bool Estimator::landed_too_far(const Channel& c, int i, std::int64_t now_ns, double phi) const noexcept {
  // Where the link can have turned to since the last plausible reading: its fastest rate over the
  // time since, plus the step a frame may show anyway. Beyond it the reading did not come back: a
  // real step, not the arm's acceleration.
  const double dt = static_cast<double>(now_ns - c.good_ns) * 1e-9;
  const double speed = config_.link_speed_rad_s[static_cast<std::size_t>(i < 3 ? i : 0)];
  return std::abs(std::remainder(phi - c.good_phi, 2.0 * std::numbers::pi)) >
         config_.max_jump_rad + speed * dt;
}

const EstimatedState& Estimator::update(std::int64_t now_ns,
                                        const std::array<bool, 3>& joint_moving) noexcept {
  const auto stale_ns = static_cast<std::int64_t>(config_.stale_periods * config_.sensor_period_s * 1e9);
  const auto frozen_ns = static_cast<std::int64_t>(config_.frozen_time_s * 1e9);
  const auto misreading_ns = static_cast<std::int64_t>(config_.misreading_time_s * 1e9);
  SensorAngles phi = state_.phi;
  SensorAngles rate = SensorAngles::Zero();
  bool all_ok = true;
  // Any joint driven shakes the whole arm and the upper structure (the reaction of its cylinder):
  // every accelerometer sensor may then read acceleration, not only those outboard of the joint.
  const bool arm_moving = joint_moving[0] || joint_moving[1] || joint_moving[2];
  for (int i = 0; i < kSensorCount; ++i) {
    Channel& c = ch_[static_cast<std::size_t>(i)];
    SensorHealth h = SensorHealth::kOk;
    double value = c.last_phi;
    double slope = 0.0;
    const double max_rate = config_.max_rate_rad_s * (i < 3 ? i + 1 : 1);
    const bool have_fit = c.seen && c.window.fit(value, slope);
    // Moving joint j turns the absolute angle of every link from j outwards; the cab never.
    const bool should_change =
        i < 3 && (joint_moving[0] || (i >= 1 && joint_moving[1]) || (i == 2 && joint_moving[2]));
    if (!c.seen) {
      h = c.error ? SensorHealth::kError : SensorHealth::kNeverSeen;
    } else if (c.error) {
      h = SensorHealth::kError;
    } else if (now_ns - c.last_receive_ns > stale_ns) {
      // Judged on when frames arrive: the latency a sensor reports dates its samples, not its link.
      h = SensorHealth::kStale;
    } else if (jump_fault(c, i, now_ns, arm_moving, c.jumped || (have_fit && std::abs(slope) > max_rate),
                          have_fit ? value : c.last_phi, misreading_ns)) {
      h = SensorHealth::kJump;
    } else if (should_change && now_ns - c.changed_time_ns > frozen_ns) {
      h = SensorHealth::kFrozen;
    } else if (config_.rate_frames[static_cast<std::size_t>(i)] &&
               now_ns - (c.rate_seen ? c.rate_receive_ns : c.first_receive_ns) > stale_ns) {
      // The machine file promises a rate stream this sensor does not deliver (any more); its
      // first angle starts the same grace a stream that never came gets.
      h = SensorHealth::kRateStale;
    }
    c.jumped = false;
    if (!c.seen || c.error) c.episode = false;  // a sensor that went silent starts afresh
    state_.dynamic[static_cast<std::size_t>(i)] = dynamic(c, i, now_ns, misreading_ns);
    state_.misreading[static_cast<std::size_t>(i)] = h == SensorHealth::kOk && c.episode;
    if (!should_change) c.changed_time_ns = c.last_time_ns;  // a still link may repeat its value
    state_.health[static_cast<std::size_t>(i)] = h;
    state_.sample_age_ns[static_cast<std::size_t>(i)] = c.seen ? now_ns - c.last_receive_ns : kNeverHeardNs;
    state_.rate_age_ns[static_cast<std::size_t>(i)] =
        config_.rate_frames[static_cast<std::size_t>(i)] && c.seen
            ? now_ns - (c.rate_seen ? c.rate_receive_ns : c.first_receive_ns)
            : kNeverHeardNs;
    if (h != SensorHealth::kOk) all_ok = false;
    if (c.seen) {
      phi[i] = std::remainder(have_fit ? value : c.last_phi, 2.0 * std::numbers::pi);  // report (-pi, pi]
      rate[i] = have_fit ? slope : 0.0;
    } else {
      // Never heard: its angle is unknown. NaN carries that through Eq. (1) and (2) into exactly
      // the joints and the pose that depend on it (a zero here made up a pose: theta = [0 pi 0]).
      phi[i] = std::numeric_limits<double>::quiet_NaN();
      rate[i] = std::numeric_limits<double>::quiet_NaN();
    }
  }
  state_.time_ns = now_ns;
  state_.phi = phi;
  state_.theta = joint_angles_from_sensors(config_.arm, phi);  // Eq. (1)
  // The time derivative of Eq. (1); the alphas are constants.
  state_.omega = JointVector(rate[0] - rate[3], rate[1] - rate[0], rate[1] - rate[2]);
  state_.pose = forward_kinematics(config_.arm, state_.theta);  // Eq. (2)
  state_.valid = all_ok;
  return state_;
}

}  // namespace exc::core
