#include "plc_link.hpp"

#include <algorithm>
#include <cmath>

namespace exc::daemon {

PlcLink::PlcLink(const core::PlcConfig& config) noexcept : config_(config) {}

can::CanFrame PlcLink::command_frame(const std::array<double, 3>& duty, bool enable) noexcept {
  for (std::size_t j = 0; j < 3; ++j) {
    const double d = std::isfinite(duty[j]) ? std::clamp(duty[j], -1.0, 1.0) : 0.0;
    sent_.duty[j] = static_cast<std::int16_t>(std::lround(d * can::kDutyMax));
  }
  sent_.counter = static_cast<std::uint8_t>((sent_.counter + 1) & 0x0F);
  sent_.enable = enable;
  can::CanFrame f = can::encode_plc_command(sent_);
  // encode_plc_command uses the default daemon address; the machine file may move it.
  can::J1939Id id = can::parse_id(f.id);
  id.source = config_.daemon_address;
  f.id = can::compose_id(id);
  return f;
}

bool PlcLink::handle(const can::CanFrame& f) noexcept {
  if (!f.extended || f.error || f.remote) return false;
  const can::J1939Id id = can::parse_id(f.id);
  if (id.pgn != can::kPgnPlcStatus || id.source != config_.source_address) return false;
  can::PlcStatus s;
  switch (can::decode_plc_status(f, s)) {
    case can::DecodeStatus::kOk:
      break;
    case can::DecodeStatus::kBadCrc:
      ++counts_.bad_crc;
      return true;
    case can::DecodeStatus::kWrongLength:
      ++counts_.bad_length;
      return true;
    default:
      ++counts_.out_of_range;
      return true;
  }
  if (!status_counter_.accept(s.counter)) {
    ++counts_.stale_counter;
    return true;
  }
  status_ = s;
  status_time_ns_ = f.timestamp_ns;
  have_status_ = true;
  ++counts_.status_frames;
  return true;
}

}  // namespace exc::daemon
