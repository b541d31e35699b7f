// libFuzzer target: decode_ssi. Invariants as for SSI2 with the SSI range (-64..64.51 deg).
#include <numbers>

#include "exc/can/j1939.hpp"
#include "fuzz_frame.hpp"

using namespace exc::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CanFrame f;
  if (!fuzz::frame_from(data, size, f)) return 0;
  SlopeReading r;
  const DecodeStatus st = decode_ssi(f, r);
  fuzz::check(st == DecodeStatus::kOk || st == DecodeStatus::kWrongId || st == DecodeStatus::kWrongLength);
  if (st != DecodeStatus::kOk) return 0;
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (const auto& [v, s] : {std::pair{r.pitch_rad, r.pitch_status}, std::pair{r.roll_rad, r.roll_status},
                             std::pair{r.pitch_rate_rad_s, r.pitch_rate_status}}) {
    fuzz::check(static_cast<int>(s) <= 3);
    if (s == SensorStatus::kOk || s == SensorStatus::kDegraded)
      fuzz::check(fuzz::finite_in(v, -64 * kDeg, 64.52 * kDeg));
    else
      fuzz::check(v == 0.0);
  }
  fuzz::check(fuzz::finite_in(r.latency_s, 0.0, 0.125));
  SlopeReading again;
  fuzz::check(decode_ssi(encode_ssi(r, r.source), again) == DecodeStatus::kOk);
  fuzz::check(again.pitch_status == r.pitch_status && again.roll_status == r.roll_status &&
              again.pitch_rate_status == r.pitch_rate_status);
  return 0;
}
