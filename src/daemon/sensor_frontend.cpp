#include "sensor_frontend.hpp"

#include "exc/can/j1939.hpp"

namespace exc::daemon {

std::uint32_t SensorFrontend::frame_id(core::Sensor s) const noexcept {
  const core::SensorMapping& m = config_.sensor[s];
  can::J1939Id id;
  id.priority = can::kPriorityControl;
  id.pgn = m.pgn == core::SlopePgn::kSsi2 ? can::kPgnSsi2 : can::kPgnSsi;
  id.source = m.source_address;
  return can::compose_id(id);
}

std::uint32_t SensorFrontend::rate_frame_id(core::Sensor s) const noexcept {
  return can::ari_id(config_.sensor[s].source_address, can::kPriorityControl);
}

bool SensorFrontend::handle_rate(const can::CanFrame& f, std::size_t i, core::Estimator& estimator,
                                 core::JointKalman* kalman) noexcept {
  const core::SensorMapping& m = config_.sensor[i];
  if (!m.rate_frame) {
    // The machine file says this sensor sends no rates: a gyro the file does not know of (or a
    // different sensor at this address). Counted so that it shows, never fed: its axis and sign
    // were never commissioned.
    ++counts_.rate_unexpected[i];
    return true;
  }
  can::AngularRate r;
  if (can::decode_ari(f, r) != can::DecodeStatus::kOk) {
    ++counts_.rate_malformed[i];
    return true;  // ours but unusable: the rate stream's staleness is judged by the estimator
  }
  const bool pitch = m.axis == core::SlopeAxis::kPitch;
  const can::SensorStatus status = pitch ? r.pitch_status : r.roll_status;
  // kError covers the error indicator, a reserved raw value and a figure of merit saying error;
  // kDegraded is usable, as for the angles.
  if (status == can::SensorStatus::kError || status == can::SensorStatus::kNotAvailable) {
    ++counts_.rate_not_valid[i];
    return true;
  }
  core::RateSample sample;
  // Dated like the angle sample: the latency byte is the sensor's own output filter, the same on
  // both frames of one sample.
  sample.time_ns = can::measurement_time_ns(f, r);
  sample.receive_time_ns = f.timestamp_ns;
  sample.rate_rad_s = m.sign * (pitch ? r.pitch_rate_rad_s : r.roll_rate_rad_s);
  const auto s = static_cast<core::Sensor>(i);
  if (!estimator.add_rate_sample(s, sample)) {
    ++counts_.rate_implausible[i];
    return true;
  }
  ++counts_.rate_frames[i];
  last_rate_[i] = sample;
  if (kalman != nullptr) kalman->add_rate_sample(s, sample.rate_rad_s, sample.time_ns);
  return true;
}

bool SensorFrontend::handle(const can::CanFrame& f, core::Estimator& estimator,
                            core::JointKalman* kalman) noexcept {
  if (!f.extended || f.error || f.remote) return false;
  const can::J1939Id id = can::parse_id(f.id);
  for (int i = 0; i < core::kSensorCount; ++i) {
    const core::SensorMapping& m = config_.sensor[static_cast<std::size_t>(i)];
    // Rate frames come from the sensor's own address, whatever its angle PGN (ssi2 or ssi).
    if (id.source == m.source_address && id.pgn == can::kPgnAri)
      return handle_rate(f, static_cast<std::size_t>(i), estimator, kalman);
    const std::uint32_t want = m.pgn == core::SlopePgn::kSsi2 ? can::kPgnSsi2 : can::kPgnSsi;
    if (id.source != m.source_address || id.pgn != want) continue;
    const auto idx = static_cast<std::size_t>(i);
    can::SlopeReading r;
    const can::DecodeStatus st =
        m.pgn == core::SlopePgn::kSsi2 ? can::decode_ssi2(f, r) : can::decode_ssi(f, r);
    if (st != can::DecodeStatus::kOk) {
      ++counts_.malformed[idx];
      return true;  // ours but unusable: the estimator sees no sample and judges staleness
    }
    const bool pitch = m.axis == core::SlopeAxis::kPitch;
    const can::SensorStatus status = pitch ? r.pitch_status : r.roll_status;
    core::SensorSample sample;
    // The sensor measured latency_s before the frame left it: date the sample when it was taken.
    sample.time_ns = can::measurement_time_ns(f, r);
    sample.receive_time_ns = f.timestamp_ns;
    sample.error = status == can::SensorStatus::kError || status == can::SensorStatus::kNotAvailable;
    sample.phi_rad = sample.error ? 0.0 : m.sign * (pitch ? r.pitch_rad : r.roll_rad);
    if (sample.error) {
      ++counts_.not_valid[idx];
    } else {
      ++counts_.frames[idx];
    }
    estimator.add_sample(static_cast<core::Sensor>(i), sample);
    if (kalman != nullptr) kalman->add_sample(static_cast<core::Sensor>(i), sample);
    return true;
  }
  return false;
}

}  // namespace exc::daemon
