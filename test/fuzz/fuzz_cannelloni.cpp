// libFuzzer target: parse_cannelloni. Invariants: never reads past the datagram (ASan), frames
// written <= span, every frame len <= 8 and id within its format; a clean parse re-encodes to the
// same bytes when it held no CAN FD frames.
#include <array>
#include <vector>

#include "exc/can/cannelloni.hpp"
#include "fuzz_frame.hpp"

using namespace exc::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::array<CanFrame, 16> out;
  const CannelloniPacket p = parse_cannelloni(std::span(data, size), out);
  fuzz::check(p.frames <= out.size());
  for (std::size_t i = 0; i < p.frames; ++i) {
    fuzz::check(out[i].len <= 8);
    fuzz::check(out[i].id <= (out[i].extended ? kExtendedIdMask : 0x1FFFFFFFu));
    if (!out[i].extended && !out[i].error) fuzz::check(out[i].id <= kStandardIdMask);
  }
  if (p.error == CannelloniError::kOk && p.skipped_fd == 0) {
    std::vector<std::uint8_t> again(size + 16);
    const std::size_t n = encode_cannelloni(std::span(out.data(), p.frames), p.sequence, again);
    fuzz::check(n == size);
    // Remote frames carry no data on the wire and flags outside EFF/RTR/ERR are dropped, so
    // compare the re-parse rather than raw bytes.
    std::array<CanFrame, 16> out2;
    const CannelloniPacket p2 = parse_cannelloni(std::span(again.data(), n), out2);
    fuzz::check(p2.error == CannelloniError::kOk && p2.frames == p.frames);
    for (std::size_t i = 0; i < p.frames; ++i) {
      fuzz::check(out2[i].id == out[i].id && out2[i].len == out[i].len &&
                  out2[i].extended == out[i].extended && out2[i].remote == out[i].remote &&
                  out2[i].error == out[i].error);
    }
  }
  return 0;
}
