// exc-teleop's terminal and joystick input (see input_devices.hpp).
#include "input_devices.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>

namespace exc::teleop {

// ---- terminal ---------------------------------------------------------------------------------

namespace {
// One saved state per process: a signal handler can reach it (restore_now) without locks.
termios g_saved{};
volatile std::sig_atomic_t g_raw_active = 0;
}  // namespace

bool RawTerminal::enable() {
  if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &g_saved) != 0) return false;
  termios raw = g_saved;
  raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
  raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);
  raw.c_cc[VMIN] = 0;
  raw.c_cc[VTIME] = 0;
  if (tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) return false;
  g_raw_active = 1;
  return true;
}

void RawTerminal::restore_now() noexcept {
  if (g_raw_active) {
    tcsetattr(STDIN_FILENO, TCSANOW, &g_saved);  // async-signal-safe (POSIX)
    g_raw_active = 0;
  }
}

RawTerminal::~RawTerminal() {
  restore_now();
}

// ---- keyboard ---------------------------------------------------------------------------------

namespace {

struct StickKey {
  char key;
  double Levers::*lever;
  double value;
};
// WASD is the left stick, IJKL the right one (+x right, +y forward).
constexpr std::array<StickKey, 8> kStickKeys{{{'w', &Levers::left_y, 1.0},
                                              {'s', &Levers::left_y, -1.0},
                                              {'a', &Levers::left_x, -1.0},
                                              {'d', &Levers::left_x, 1.0},
                                              {'i', &Levers::right_y, 1.0},
                                              {'k', &Levers::right_y, -1.0},
                                              {'j', &Levers::right_x, -1.0},
                                              {'l', &Levers::right_x, 1.0}}};

std::int64_t to_ns(double s) {
  return static_cast<std::int64_t>(s * 1e9);
}

}  // namespace

KeyboardSticks::KeyboardSticks(double repeat_delay_s, double repeat_gap_s) noexcept
    : delay_ns_(to_ns(repeat_delay_s)), gap_ns_(to_ns(repeat_gap_s)) {}

Action KeyboardSticks::key(unsigned char c, std::int64_t now_ns) noexcept {
  if (esc_ == 1) {
    if (c == '[' || c == 'O') {
      esc_ = 2;
      return Action::kNone;
    }
    esc_ = 0;  // ESC + key in one read is Alt+key: the key alone counts
  } else if (esc_ == 2) {
    if (c >= 0x40 && c <= 0x7e) esc_ = 0;  // the final byte of the sequence
    return Action::kNone;
  }
  if (c == 27) {
    esc_ = 1;
    return Action::kNone;
  }
  // Any key continues the stream (it is what keeps an armed deadman held), and a key equal to
  // the previous one within the repeat delay is the terminal's auto-repeat.
  const bool alive = stream_alive(now_ns);
  if (!alive) armed_ = false;
  repeating_ = alive && c == last_key_;
  last_key_ = c;
  last_ns_ = now_ns;
  switch (c) {
    case ' ':
      armed_ = true;
      return Action::kNone;
    case 'q':
    case 3:  // Ctrl-C (ISIG is off in raw mode)
    case 4:  // Ctrl-D
      return Action::kQuit;
    case 'm':
      return Action::kMode;
    case 'b':
      return Action::kLock;
    case '+':
    case '=':
      return Action::kSpeedUp;
    case '-':
      return Action::kSpeedDown;
    case 'E':
      return Action::kEnable;
    case 'X':
      return Action::kDisable;
    case 'C':
      return Action::kCancel;
    case 'D':
      return Action::kDig;
    case 'G':
      return Action::kGrade;
    case 'P':
      return Action::kPause;
    case 'R':
      return Action::kResume;
    case 'T':
      return Action::kTrajectory;
    case ':':
      return Action::kPrompt;
    case '\r':
    case '\n':
      return Action::kEnter;
    case 127:
    case 8:
      return Action::kBackspace;
    default:
      return Action::kNone;
  }
}

Action KeyboardSticks::end_of_read() noexcept {
  if (esc_ != 1) return Action::kNone;
  esc_ = 0;
  return Action::kEscape;
}

bool KeyboardSticks::stream_alive(std::int64_t now_ns) const noexcept {
  if (last_key_ == 0) return false;
  return now_ns - last_ns_ <= (repeating_ ? gap_ns_ : delay_ns_);
}

Levers KeyboardSticks::levers(std::int64_t now_ns) const noexcept {
  Levers l;
  if (!stream_alive(now_ns)) return l;
  for (const StickKey& k : kStickKeys) {
    if (k.key == static_cast<char>(last_key_)) l.*k.lever = k.value;
  }
  return l;
}

bool KeyboardSticks::deadman(std::int64_t now_ns) noexcept {
  if (armed_ && !stream_alive(now_ns)) armed_ = false;
  return armed_;
}

void KeyboardSticks::release_all() noexcept {
  armed_ = false;
  last_key_ = 0;
  repeating_ = false;
}

const char* KeyboardSticks::help() noexcept {
  return "hold space, then WASD (left stick) / IJKL (right) m mode b lock +/- speed q quit";
}

const char* KeyboardSticks::help_tasks() noexcept {
  return "E enable X disable D dig G grade P pause R resume C cancel T trajectory :command";
}

// ---- joystick / gamepad -------------------------------------------------------------------------

const char* to_string(DeviceFormat f) noexcept {
  switch (f) {
    case DeviceFormat::kJs:
      return "js";
    case DeviceFormat::kEvdev:
      return "evdev";
    case DeviceFormat::kAuto:
      break;
  }
  return "auto";
}

std::optional<DeviceEvent> decode(const js_event& e) noexcept {
  const auto type = static_cast<unsigned>(e.type & ~JS_EVENT_INIT);
  DeviceEvent d;
  d.number = e.number;
  d.init = (e.type & JS_EVENT_INIT) != 0;
  if (type == JS_EVENT_AXIS) {
    d.kind = DeviceEvent::Kind::kAxis;
    d.value = std::clamp(static_cast<double>(e.value) / 32767.0, -1.0, 1.0);
  } else if (type == JS_EVENT_BUTTON) {
    d.kind = DeviceEvent::Kind::kButton;
    d.value = e.value != 0 ? 1.0 : 0.0;
  } else {
    return std::nullopt;
  }
  return d;
}

EvdevDecoder::EvdevDecoder(int abs_min, int abs_max) noexcept {
  min_.fill(abs_min);
  max_.fill(abs_max);
}

void EvdevDecoder::set_range(int code, int min, int max) noexcept {
  if (code < 0 || code >= kCodes || min >= max) return;
  min_[static_cast<std::size_t>(code)] = min;
  max_[static_cast<std::size_t>(code)] = max;
}

std::optional<DeviceEvent> EvdevDecoder::decode(const input_event& e) const noexcept {
  DeviceEvent d;
  d.number = e.code;
  if (e.type == EV_ABS) {
    if (e.code >= kCodes) return std::nullopt;
    const double lo = min_[e.code], hi = max_[e.code];
    d.kind = DeviceEvent::Kind::kAxis;
    d.value = std::clamp(2.0 * (static_cast<double>(e.value) - lo) / (hi - lo) - 1.0, -1.0, 1.0);
    return d;
  }
  if (e.type == EV_KEY && (e.value == 0 || e.value == 1)) {  // 2 = the key's auto-repeat
    d.kind = DeviceEvent::Kind::kButton;
    d.value = e.value;
    return d;
  }
  return std::nullopt;
}

Action GamepadState::event(const DeviceEvent& e) noexcept {
  if (e.kind == DeviceEvent::Kind::kAxis) {
    const auto set = [&](const AxisSource& a, double& lever) {
      if (a.number == e.number) lever = std::clamp(a.sign * e.value, -1.0, 1.0);
    };
    set(map_.left_x, levers_.left_x);
    set(map_.left_y, levers_.left_y);
    set(map_.right_x, levers_.right_x);
    set(map_.right_y, levers_.right_y);
    return Action::kNone;
  }
  const bool pressed = e.value != 0;
  const ButtonMap& b = map_.buttons;
  if (e.number == b.deadman) deadman_ = pressed;
  if (!pressed || e.init) return Action::kNone;
  if (e.number == b.mode) return Action::kMode;
  if (e.number == b.lock) return Action::kLock;
  if (e.number == b.enable) return Action::kEnable;
  if (e.number == b.disable) return Action::kDisable;
  if (e.number == b.cancel) return Action::kCancel;
  if (e.number == b.pause) return Action::kPause;
  if (e.number == b.resume) return Action::kResume;
  if (e.number == b.speed_up) return Action::kSpeedUp;
  if (e.number == b.speed_down) return Action::kSpeedDown;
  return Action::kNone;
}

InputDevice::InputDevice(int fd, DeviceFormat format, std::string name, const DeviceMap& map) noexcept
    : fd_(fd), format_(format), name_(std::move(name)), evdev_(map.abs_min, map.abs_max) {}

InputDevice::~InputDevice() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<InputDevice> InputDevice::open(const std::string& path, DeviceFormat format,
                                               const TeleopMap& map, std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    error = "cannot open joystick '" + path + "': " + std::strerror(errno);
    return nullptr;
  }
  const auto refuse = [&](const std::string& why) -> std::unique_ptr<InputDevice> {
    ::close(fd);
    error = "joystick '" + path + "': " + why;
    return nullptr;
  };
  struct stat st {};
  if (::fstat(fd, &st) != 0) return refuse(std::string("cannot stat: ") + std::strerror(errno));
  const bool recorded = S_ISFIFO(st.st_mode) || S_ISREG(st.st_mode);
  if (!recorded && !S_ISCHR(st.st_mode)) return refuse("not a device, FIFO or file");
  std::uint32_t js_version = 0;
  int ev_version = 0;
  const bool is_js = !recorded && ::ioctl(fd, JSIOCGVERSION, &js_version) == 0;
  const bool is_ev = !recorded && !is_js && ::ioctl(fd, EVIOCGVERSION, &ev_version) == 0;
  if (recorded) {
    if (format == DeviceFormat::kAuto)
      return refuse("a FIFO or file holds recorded events: say which kind with --joystick-format js|evdev");
  } else if (format == DeviceFormat::kAuto) {
    if (!is_js && !is_ev)
      return refuse("not a joystick or gamepad (answers neither the js nor the evdev ioctl)");
    format = is_js ? DeviceFormat::kJs : DeviceFormat::kEvdev;
  } else if ((format == DeviceFormat::kJs && !is_js) || (format == DeviceFormat::kEvdev && !is_ev)) {
    return refuse(std::string("not a ") + to_string(format) + " device (the " + to_string(format) +
                  " ioctl is not answered)");
  }
  const DeviceMap& dm = format == DeviceFormat::kJs ? map.js : map.evdev;
  std::string name = path;
  char label[128] = {};
  if (is_js && ::ioctl(fd, JSIOCGNAME(sizeof(label) - 1), label) >= 0) name = label;
  if (is_ev && ::ioctl(fd, EVIOCGNAME(sizeof(label) - 1), label) >= 0) name = label;
  std::unique_ptr<InputDevice> dev(new InputDevice(fd, format, name, dm));
  if (is_ev) {
    // The device's own ranges (a real pad's sticks may be 0..255 or -32768..32767).
    for (const AxisSource* a : {&dm.left_x, &dm.left_y, &dm.right_x, &dm.right_y}) {
      input_absinfo info{};
      if (::ioctl(fd, EVIOCGABS(a->number), &info) == 0)
        dev->evdev_.set_range(a->number, info.minimum, info.maximum);
    }
  }
  return dev;
}

bool InputDevice::read(std::vector<DeviceEvent>& out, std::string& why) {
  const std::size_t size = format_ == DeviceFormat::kJs ? sizeof(js_event) : sizeof(input_event);
  unsigned char buf[64 * sizeof(input_event)];
  for (;;) {
    const ssize_t r = ::read(fd_, buf, sizeof(buf));
    if (r == 0) {
      why = "disconnected (end of file)";
      return false;
    }
    if (r < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      why = std::string("read failed: ") + std::strerror(errno);  // ENODEV: unplugged
      return false;
    }
    pending_.insert(pending_.end(), buf, buf + r);
    std::size_t used = 0;
    for (; pending_.size() - used >= size; used += size) {
      std::optional<DeviceEvent> e;
      if (format_ == DeviceFormat::kJs) {
        js_event js{};
        std::memcpy(&js, pending_.data() + used, sizeof(js));
        e = decode(js);
      } else {
        input_event ev{};
        std::memcpy(&ev, pending_.data() + used, sizeof(ev));
        e = evdev_.decode(ev);
      }
      if (e) out.push_back(*e);
    }
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(used));
  }
}

}  // namespace exc::teleop
