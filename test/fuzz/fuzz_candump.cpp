// libFuzzer target: parse_candump_line. Invariants: malformed lines carry a message and a column
// inside the line; parsed frames have len <= 8 and ids within their format, and format again to
// a line that parses to the same frame.
#include <array>
#include <string_view>

#include "exc/can/candump.hpp"
#include "fuzz_frame.hpp"

using namespace exc::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  CandumpRecord rec;
  const CandumpParse p = parse_candump_line(line, rec);
  if (p.kind == CandumpLineKind::kMalformed) {
    fuzz::check(p.error != nullptr && p.column <= size);
    return 0;
  }
  if (p.kind != CandumpLineKind::kFrame) return 0;
  const CanFrame& f = rec.frame;
  fuzz::check(f.len <= 8);
  fuzz::check(f.timestamp_ns >= 0);
  if (!f.error) fuzz::check(f.id <= (f.extended ? kExtendedIdMask : kStandardIdMask));
  fuzz::check(rec.iface[0] != '\0' && rec.iface.back() == '\0');
  std::array<char, kCandumpMaxLine> buf;
  const std::size_t n = format_candump_line(f, f.timestamp_ns, rec.iface.data(), buf);
  fuzz::check(n > 0);
  CandumpRecord again;
  fuzz::check(parse_candump_line(std::string_view(buf.data(), n), again).kind == CandumpLineKind::kFrame);
  fuzz::check(again.frame.id == f.id && again.frame.len == f.len && again.frame.extended == f.extended &&
              again.frame.remote == f.remote && again.frame.error == f.error);
  if (!f.remote) fuzz::check(again.frame.data == f.data);
  // Microseconds survive the round trip, finer digits are truncated.
  fuzz::check(again.frame.timestamp_ns == f.timestamp_ns / 1000 * 1000);
  return 0;
}
