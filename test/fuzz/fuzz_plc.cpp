// libFuzzer target: decode_plc_command and decode_plc_status on the same frame. Invariants: on kOk
// every duty is within +-kDutyMax, counter and state in range, and the frame re-encodes to exactly
// the same bytes (the decoders accept only what the encoders produce).
#include "exc/can/j1939.hpp"
#include "fuzz_frame.hpp"

using namespace exc::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CanFrame f;
  if (!fuzz::frame_from(data, size, f)) return 0;
  PlcCommand c;
  if (decode_plc_command(f, c) == DecodeStatus::kOk) {
    for (const std::int16_t d : c.duty) fuzz::check(d >= -kDutyMax && d <= kDutyMax);
    fuzz::check(c.counter <= 15);
    fuzz::check(encode_plc_command(c).data == f.data);
  }
  PlcStatus s;
  if (decode_plc_status(f, s) == DecodeStatus::kOk) {
    fuzz::check(static_cast<int>(s.state) <= 3);
    fuzz::check(s.boom_duty_echo >= -kDutyMax && s.boom_duty_echo <= kDutyMax);
    fuzz::check(s.stick_duty_echo >= -kDutyMax && s.stick_duty_echo <= kDutyMax);
    fuzz::check(encode_plc_status(s).data == f.data);
  }
  (void)parse_id(f.id);
  fuzz::check(compose_id(parse_id(f.id & kExtendedIdMask & ~(1u << 25))) ==
              (f.id & kExtendedIdMask & ~(1u << 25)));
  AliveCounter ac(16);
  (void)ac.accept(f.data[0]);
  (void)ac.accept(f.data[1]);
  return 0;
}
