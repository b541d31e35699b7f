// libFuzzer target: decode_ssi2. Invariants: only kOk/kWrongId/kWrongLength; on kOk the angles are
// finite and within the SPN range (-250..252 deg) or exactly 0 when not usable, latency 0..125 ms,
// and encoding the reading decodes to the same statuses.
#include <numbers>

#include "exc/can/j1939.hpp"
#include "fuzz_frame.hpp"

using namespace exc::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CanFrame f;
  if (!fuzz::frame_from(data, size, f)) return 0;
  SlopeReading r;
  const DecodeStatus st = decode_ssi2(f, r);
  fuzz::check(st == DecodeStatus::kOk || st == DecodeStatus::kWrongId || st == DecodeStatus::kWrongLength);
  if (st != DecodeStatus::kOk) return 0;
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (const auto& [v, s] : {std::pair{r.pitch_rad, r.pitch_status}, std::pair{r.roll_rad, r.roll_status}}) {
    fuzz::check(static_cast<int>(s) <= 3);
    if (s == SensorStatus::kOk || s == SensorStatus::kDegraded)
      fuzz::check(fuzz::finite_in(v, -250 * kDeg, 252 * kDeg));
    else
      fuzz::check(v == 0.0);
  }
  fuzz::check(fuzz::finite_in(r.latency_s, 0.0, 0.125));
  SlopeReading again;
  fuzz::check(decode_ssi2(encode_ssi2(r, r.source), again) == DecodeStatus::kOk);
  fuzz::check(again.pitch_status == r.pitch_status && again.roll_status == r.roll_status);
  fuzz::check(std::abs(again.pitch_rad - r.pitch_rad) <= 0.6 / 32768.0 * kDeg);
  return 0;
}
