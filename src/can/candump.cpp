// candump -l log line parser/formatter, the replay:FILE bus and the log writer.
#include "exc/can/candump.hpp"

#include <linux/can.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include "clock.hpp"
#include "exc/core/file_input.hpp"

namespace exc::can {
namespace {

constexpr std::uint32_t kErrFlag = CAN_ERR_FLAG;

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t';
}

constexpr char kHex[] = "0123456789ABCDEF";

/// Appends to a fixed buffer; remembers overflow instead of failing at every step.
struct Out {
  std::span<char> buf;
  std::size_t n = 0;
  bool overflow = false;
  void put(char c) noexcept {
    if (n < buf.size())
      buf[n++] = c;
    else
      overflow = true;
  }
  void put(std::string_view s) noexcept {
    for (const char c : s) put(c);
  }
  void hex(std::uint32_t v, int digits) noexcept {
    for (int i = digits - 1; i >= 0; --i) put(kHex[(v >> (4 * i)) & 0xFu]);
  }
  void dec(std::uint64_t v, int min_digits) noexcept {
    char tmp[20];
    int k = 0;
    do {
      tmp[k++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0 && k < 20);
    for (int i = k; i < min_digits; ++i) put('0');
    while (k > 0) put(tmp[--k]);
  }
};

}  // namespace

namespace {

// A position in a candump line; each step of the parse advances it and returns nullptr, or the
// reason it stopped with pos at the offending character.
struct Cursor {
  std::string_view line;
  std::size_t pos = 0;
  [[nodiscard]] bool at_end() const noexcept { return pos >= line.size(); }
  [[nodiscard]] char peek() const noexcept { return line[pos]; }
  void skip_spaces() noexcept {
    while (!at_end() && is_space(line[pos])) ++pos;
  }
};

// "(secs.frac) ": seconds up to 10 digits, checked so that nanoseconds fit an int64.
const char* parse_timestamp(Cursor& c, std::int64_t& time_ns) noexcept {
  ++c.pos;  // '('
  std::int64_t secs = 0;
  std::size_t digits = 0;
  while (!c.at_end() && c.peek() >= '0' && c.peek() <= '9') {
    if (++digits > 10) return "timestamp seconds too long";
    secs = secs * 10 + (c.line[c.pos++] - '0');
  }
  if (digits == 0) return "expected timestamp seconds after '('";
  if (secs > 9'223'372'035) return "timestamp seconds out of range";  // ns must fit int64
  if (c.at_end() || c.peek() != '.') return "expected '.' in the timestamp";
  ++c.pos;
  std::int64_t frac_ns = 0;
  std::int64_t scale = 100'000'000;
  digits = 0;
  while (!c.at_end() && c.peek() >= '0' && c.peek() <= '9') {
    if (++digits > 9) return "timestamp fraction longer than 9 digits";
    frac_ns += (c.line[c.pos++] - '0') * scale;
    scale /= 10;
  }
  if (digits == 0) return "expected timestamp fraction after '.'";
  if (c.at_end() || c.peek() != ')') return "expected ')' after the timestamp";
  ++c.pos;
  if (c.at_end() || !is_space(c.peek())) return "expected a space after the timestamp";
  c.skip_spaces();
  time_ns = secs * 1'000'000'000 + frac_ns;
  return nullptr;
}

// The interface name: printable ASCII, shorter than the record's field.
const char* parse_iface(Cursor& c, std::size_t capacity, std::size_t& start, std::size_t& len) noexcept {
  start = c.pos;
  while (!c.at_end() && !is_space(c.peek())) {
    const auto ch = static_cast<unsigned char>(c.peek());
    if (ch < 0x21 || ch > 0x7E) return "interface name must be printable ASCII";
    ++c.pos;
  }
  len = c.pos - start;
  if (len == 0) return "expected an interface name";
  if (len >= capacity) {
    c.pos = start;
    return "interface name longer than 15 characters";
  }
  if (c.at_end()) return "expected a frame after the interface name";
  c.skip_spaces();
  return nullptr;
}

// "ID#": 3 hex digits standard, 8 extended (or an error frame's flag).
const char* parse_identifier(Cursor& c, CanFrame& f) noexcept {
  const std::size_t id_start = c.pos;
  std::uint32_t id = 0;
  while (!c.at_end() && c.peek() != '#') {
    const int h = hex_value(c.peek());
    if (h < 0) return "bad hex digit in the identifier";
    if (c.pos - id_start >= 8) return "identifier longer than 8 hex digits";
    id = id << 4 | static_cast<std::uint32_t>(h);
    ++c.pos;
  }
  const std::size_t id_len = c.pos - id_start;
  if (c.at_end()) return "expected '#' after the identifier";
  if (id_len == 3) {
    if (id > CAN_SFF_MASK) {
      c.pos = id_start;
      return "standard identifier above 0x7FF";
    }
    f.id = id;
  } else if (id_len == 8) {
    if ((id & kErrFlag) != 0) {
      f.error = true;
      f.id = id & CAN_ERR_MASK;
    } else if (id > CAN_EFF_MASK) {
      c.pos = id_start;
      return "extended identifier above 0x1FFFFFFF";
    } else {
      f.extended = true;
      f.id = id;
    }
  } else {
    c.pos = id_start;
    return "identifier must have 3 (standard) or 8 (extended) hex digits";
  }
  ++c.pos;  // '#'
  return nullptr;
}

// After '#': a remote frame's R and length, or up to 8 data bytes in hex.
const char* parse_payload(Cursor& c, CanFrame& f) noexcept {
  if (!c.at_end() && c.peek() == '#') return "CAN FD frames are not supported";
  if (!c.at_end() && (c.peek() == 'R' || c.peek() == 'r')) {
    if (f.error) return "an error frame cannot be a remote frame";
    f.remote = true;
    ++c.pos;
    if (!c.at_end() && !is_space(c.peek())) {
      const char ch = c.peek();
      if (ch < '0' || ch > '8') return "remote frame length must be one digit 0..8";
      f.len = static_cast<std::uint8_t>(ch - '0');
      ++c.pos;
    }
    return nullptr;
  }
  while (!c.at_end() && !is_space(c.peek())) {
    const int hi = hex_value(c.peek());
    if (hi < 0) return "bad hex digit in the data";
    if (c.pos + 1 >= c.line.size() || is_space(c.line[c.pos + 1]))
      return "odd number of hex digits in the data";
    const int lo = hex_value(c.line[c.pos + 1]);
    if (lo < 0) {
      ++c.pos;
      return "bad hex digit in the data";
    }
    if (f.len == 8) return "more than 8 data bytes";
    f.data[f.len++] = static_cast<std::uint8_t>(hi << 4 | lo);
    c.pos += 2;
  }
  return nullptr;
}

// What may follow the frame: python-can appends the direction, " R" (received) or " T" (transmitted).
const char* parse_trailer(Cursor& c) noexcept {
  if (c.at_end()) return nullptr;
  if (!is_space(c.peek())) return "unexpected character after the frame";
  c.skip_spaces();
  if (c.pos + 1 != c.line.size() ||
      (c.peek() != 'R' && c.peek() != 'T' && c.peek() != 'r' && c.peek() != 't')) {
    return "unexpected text after the frame";
  }
  return nullptr;
}

}  // namespace

CandumpParse parse_candump_line(std::string_view line, CandumpRecord& out) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || is_space(line.back())))
    line.remove_suffix(1);
  Cursor c{line};
  c.skip_spaces();
  if (c.at_end() || c.peek() != '(') return {CandumpLineKind::kSkipped, nullptr, 0};
  CanFrame f;
  std::size_t iface_start = 0;
  std::size_t iface_len = 0;
  const char* why = parse_timestamp(c, f.timestamp_ns);
  if (why == nullptr) why = parse_iface(c, std::tuple_size_v<decltype(out.iface)>, iface_start, iface_len);
  if (why == nullptr) why = parse_identifier(c, f);
  if (why == nullptr) why = parse_payload(c, f);
  if (why == nullptr) why = parse_trailer(c);
  if (why != nullptr) return {CandumpLineKind::kMalformed, why, c.pos};
  out.frame = f;
  out.iface.fill('\0');
  std::copy_n(line.begin() + static_cast<std::ptrdiff_t>(iface_start), iface_len, out.iface.begin());
  return {CandumpLineKind::kFrame, nullptr, 0};
}

std::size_t format_candump_line(const CanFrame& f, std::int64_t time_ns, std::string_view iface,
                                std::span<char> buf) noexcept {
  if (f.len > 8 || iface.empty() || iface.size() > 15) return 0;
  if (time_ns < 0) time_ns = 0;
  Out o{buf};
  o.put('(');
  o.dec(static_cast<std::uint64_t>(time_ns / 1'000'000'000), 1);
  o.put('.');
  o.dec(static_cast<std::uint64_t>(time_ns % 1'000'000'000 / 1000), 6);  // candump writes microseconds
  o.put(") ");
  o.put(iface);
  o.put(' ');
  if (f.error)
    o.hex((f.id & CAN_ERR_MASK) | kErrFlag, 8);
  else if (f.extended)
    o.hex(f.id & CAN_EFF_MASK, 8);
  else
    o.hex(f.id & CAN_SFF_MASK, 3);
  o.put('#');
  if (f.remote && !f.error) {
    o.put('R');
    if (f.len > 0) o.put(static_cast<char>('0' + f.len));
  } else {
    for (std::size_t i = 0; i < f.len; ++i) o.hex(f.data[i], 2);
  }
  return o.overflow ? 0 : o.n;
}

// ---- replay ---------------------------------------------------------------------------------
ReplayBus::ReplayBus(const std::string& path, std::span<const std::uint32_t> rx_ids, bool paced)
    : paced_(paced) {
  // Opened without blocking and refused unless a regular file of bounded size (a FIFO hung the
  // open, /dev/zero grew one line to 2 GB); streamed line by line through a fixed buffer, with
  // the diagnostics capped (a log of 10 M bad lines printed 10 M warnings and took 2 GB).
  std::vector<std::uint32_t> ids(rx_ids.begin(), rx_ids.end());
  std::sort(ids.begin(), ids.end());
  std::uint64_t frames_in_log = 0;
  try {
    core::InputFile in(path, kReplayMaxBytes, "candump log");
    core::LineReader lines(in, kReplayMaxLine);
    std::string_view line;
    CandumpRecord rec;
    for (core::LineReader::Status st; (st = lines.next(line)) != core::LineReader::Status::kEnd;) {
      CandumpParse p{};
      if (st == core::LineReader::Status::kTooLong) {
        p = {CandumpLineKind::kMalformed, "line longer than 4096 characters", kReplayMaxLine};
      } else {
        p = parse_candump_line(line, rec);
      }
      if (p.kind == CandumpLineKind::kMalformed) {
        ++stats_.rx_errors;
        if (diagnostics_.size() < kReplayMaxDiagnostics) {
          diagnostics_.push_back(path + ":" + std::to_string(lines.line_number()) + ": " + p.error +
                                 " (column " + std::to_string(p.column + 1) + ")");
        }
        continue;
      }
      if (p.kind != CandumpLineKind::kFrame) continue;
      ++frames_in_log;
      if (!ids.empty() && !rec.frame.error &&
          !(rec.frame.extended && std::binary_search(ids.begin(), ids.end(), rec.frame.id))) {
        continue;
      }
      if (frames_.size() == kReplayMaxFrames) {
        throw std::runtime_error("replay:" + path + ": more than " + std::to_string(kReplayMaxFrames) +
                                 " frames (split the log)");
      }
      frames_.push_back(rec.frame);
    }
  } catch (const core::FileInputError& e) {
    throw std::runtime_error("replay:" + e.path() + ": " + e.rule());
  }
  if (frames_in_log == 0) {
    throw std::runtime_error(
        "replay:" + path + ": no valid frame in the log (" + std::to_string(stats_.rx_errors) +
        " malformed line" + (stats_.rx_errors == 1 ? "" : "s") +
        (diagnostics_.empty() ? std::string() : "; first: " + diagnostics_.front()) + ")");
  }
  if (paced_ && !frames_.empty()) offset_ns_ = detail::monotonic_ns() - frames_.front().timestamp_ns;
}

IoStatus ReplayBus::send(const CanFrame& /*frame*/) noexcept {
  ++stats_.tx_frames;  // nobody listens to a log
  return IoStatus::kOk;
}

IoStatus ReplayBus::receive(CanFrame& frame, std::int64_t timeout_ns) noexcept {
  if (next_ >= frames_.size()) return IoStatus::kClosed;
  CanFrame f = frames_[next_];
  if (paced_) {
    f.timestamp_ns += offset_ns_;
    const std::int64_t now = detail::monotonic_ns();
    if (f.timestamp_ns > now) {
      if (timeout_ns == 0 || (timeout_ns > 0 && f.timestamp_ns - now > timeout_ns)) {
        // Not due within the timeout: sleep the timeout out so callers see real waiting.
        if (timeout_ns > 0) {
          const timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000),
                            static_cast<long>(timeout_ns % 1'000'000'000)};
          ::nanosleep(&ts, nullptr);
        }
        return IoStatus::kTimeout;
      }
      const std::int64_t wait = f.timestamp_ns - now;
      const timespec ts{static_cast<time_t>(wait / 1'000'000'000), static_cast<long>(wait % 1'000'000'000)};
      ::nanosleep(&ts, nullptr);
    }
  }
  ++next_;
  if (f.error) {
    ++stats_.error_frames;
    state_ = next_bus_state(state_, f);
  } else {
    ++stats_.rx_frames;
  }
  frame = f;
  return IoStatus::kOk;
}

std::unique_ptr<CanBus> open_replay(std::string_view path, std::span<const std::uint32_t> rx_ids) {
  if (path.empty()) throw std::runtime_error("CAN bus URL 'replay:': expected replay:FILE");
  auto bus = std::make_unique<ReplayBus>(std::string(path), rx_ids, true);
  for (const std::string& d : bus->diagnostics()) std::cerr << "warning: " << d << " (line skipped)\n";
  if (bus->malformed_lines() > bus->diagnostics().size()) {
    std::cerr << "warning: replay:" << path << ": " << bus->malformed_lines() - bus->diagnostics().size()
              << " more malformed lines skipped (" << bus->malformed_lines() << " in all, "
              << bus->frame_count() << " frames kept)\n";
  }
  return bus;
}

// ---- writer ---------------------------------------------------------------------------------
CandumpWriter::CandumpWriter(const std::string& path, std::string iface)
    : path_(path), iface_(std::move(iface)), buffer_(new char[64 * 1024]) {
  if (iface_.empty() || iface_.size() > 15) {
    throw std::runtime_error(path_ + ": candump interface name '" + iface_ + "' must be 1..15 characters");
  }
  file_ = std::fopen(path_.c_str(), "w");
  if (file_ == nullptr)
    throw std::runtime_error(path_ + ": cannot create candump log: " + std::strerror(errno));
  std::setvbuf(file_, buffer_.get(), _IOFBF, 64 * 1024);
}

CandumpWriter::~CandumpWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

bool CandumpWriter::write(const CanFrame& f, std::int64_t time_ns) noexcept {
  std::array<char, kCandumpMaxLine> line{};
  // One byte kept back for the newline.
  const std::size_t n = format_candump_line(f, time_ns, iface_, std::span(line).first(line.size() - 1));
  if (n == 0) return false;
  line[n] = '\n';
  return std::fwrite(line.data(), 1, n + 1, file_) == n + 1;
}

bool CandumpWriter::flush() noexcept {
  return std::fflush(file_) == 0;
}

}  // namespace exc::can
