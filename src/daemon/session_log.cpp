#include "session_log.hpp"

#include <lcm/eventlog.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "exc/can/candump.hpp"
#include "exc/lcm/channels.hpp"
#include "options.hpp"

namespace exc::daemon {
namespace {

namespace fs = std::filesystem;

std::int64_t clock_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The channels recorded as they were on the wire; their index is RawRecord::channel.
constexpr std::array<const char*, 5> kRawChannels{lcm::kTeleopChannel, lcm::kTaskChannel, lcm::kReplyChannel,
                                                  lcm::kTaskStatusChannel, lcm::kSimTruthChannel};
// EXC_TASK_STATUS is written from the loop's snapshots (every change, in order), not the wire's.
constexpr std::uint8_t kWireTaskStatus = 3;

// exc.arm_state_t MODE_* (arm_state_t.lcm).
constexpr const char* kMode[] = {"neutral", "joint teleop", "cartesian teleop", "trajectory",
                                 "dig",     "grade",        "calibration sweep"};
constexpr const char* kSensor[] = {"boom", "stick", "bucket", "cab"};
constexpr const char* kHealth[] = {"ok", "never heard", "stale", "frozen", "jump", "error", "rate stale"};
constexpr const char* kTaskState[] = {"idle",      "accepted", "running", "succeeded",
                                      "cancelled", "failed",   "rejected"};

const char* mode_name(std::int8_t m) {
  if (m == exc::arm_state_t::MODE_FAULT) return "fault";
  return m >= 0 && m < 7 ? kMode[m] : "unknown";
}

std::string utc_stamp(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

}  // namespace

// The writer thread's state: the open files and what the events are judged against.
struct SessionLog::Impl {
  struct Stream {
    Stream(const char* k, const char* e) : kind(k), ext(e) {}
    const char* kind;
    const char* ext;
    std::FILE* file = nullptr;  // CAN and events
    lcm_eventlog_t* lcm = nullptr;
    int part = -1;
    std::uint64_t bytes = 0;
    std::string path;
  };
  SessionLogOptions o;
  std::string prefix;  // DIR/session-<UTC start>
  Stream can{"can", "log"}, lcm{"lcm", "lcmlog"}, events{"events", "txt"};
  std::int64_t offset_ns = 0;  // wall clock - loop time, fixed at the first record
  bool have_offset = false;
  std::int64_t last_loop_ns = 0, last_mono_ns = 0;  // the newest state: places raw messages
  bool have_state = false;
  lcm::ArmStateSnapshot last_state{};
  lcm::TaskStatusSnapshot last_status{};
  bool have_status = false;
  std::int64_t status_seq = 0;
  std::uint64_t reported_drops = 0;
  std::atomic<std::uint64_t> can_frames{0}, lcm_events{0}, event_lines{0}, write_errors{0}, files_opened{0},
      files_deleted{0}, bytes{0};
  std::vector<std::uint8_t> buffer;

  void open(Stream& s) {
    close(s);
    ++s.part;
    char name[32];
    std::snprintf(name, sizeof name, "-%s-%04d.%s", s.kind, s.part, s.ext);
    s.path = prefix + name;
    s.bytes = 0;
    if (&s == &lcm) {
      s.lcm = lcm_eventlog_create(s.path.c_str(), "w");
      if (s.lcm == nullptr) throw std::runtime_error(s.path + ": " + std::strerror(errno));
    } else {
      s.file = std::fopen(s.path.c_str(), "w");
      if (s.file == nullptr) throw std::runtime_error(s.path + ": " + std::strerror(errno));
    }
    ++files_opened;
  }
  static void close(Stream& s) noexcept {
    if (s.file != nullptr) std::fclose(s.file);
    if (s.lcm != nullptr) lcm_eventlog_destroy(s.lcm);
    s.file = nullptr;
    s.lcm = nullptr;
  }
  void flush() noexcept {
    if (can.file != nullptr) std::fflush(can.file);
    if (events.file != nullptr) std::fflush(events.file);
    if (lcm.lcm != nullptr) std::fflush(lcm.lcm->f);
  }
  /// Rotates a stream past its bound (a failed open counts and retries at the next record).
  void rotate_if_full(Stream& s) noexcept {
    if (s.bytes < o.max_file_bytes && (s.file != nullptr || s.lcm != nullptr)) return;
    try {
      open(s);
      enforce_total();
    } catch (const std::exception&) {
      ++write_errors;
    }
  }
  /// Deletes the oldest session files of DIR (by name: the start stamp and the part number sort
  /// in time) while they exceed the total, never a file still open.
  void enforce_total() {
    std::vector<std::pair<fs::path, std::uint64_t>> files;
    std::uint64_t total = 0;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(o.dir, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("session-", 0) != 0 || !e.is_regular_file(ec)) continue;
      const std::uint64_t size = e.file_size(ec);
      files.emplace_back(e.path(), ec ? 0 : size);
      total += ec ? 0 : size;
    }
    std::sort(files.begin(), files.end(),
              [](const auto& a, const auto& b) { return a.first.filename() < b.first.filename(); });
    for (const auto& [path, size] : files) {
      if (total <= o.max_total_bytes) break;
      if (path == can.path || path == lcm.path || path == events.path) continue;
      if (fs::remove(path, ec)) {
        total -= size;
        ++files_deleted;
      }
    }
  }

  void write_frame(const can::CanFrame& f, std::int64_t time_ns) noexcept {
    rotate_if_full(can);
    if (can.file == nullptr) return;
    std::array<char, can::kCandumpMaxLine> line{};
    const std::size_t n = can::format_candump_line(f, time_ns + offset_ns, "can0", line);
    if (n == 0) return;
    line[n] = '\n';  // kCandumpMaxLine leaves room
    if (std::fwrite(line.data(), 1, n + 1, can.file) != n + 1) ++write_errors;
    can.bytes += n + 1;
    bytes += n + 1;
    ++can_frames;
  }
  void write_event(const char* channel, std::int64_t time_ns, const void* data, std::size_t len) noexcept {
    rotate_if_full(lcm);
    if (lcm.lcm == nullptr) return;
    lcm_eventlog_event_t ev{};
    ev.timestamp = (time_ns + offset_ns) / 1000;  // LCM logs count microseconds
    ev.channellen = static_cast<std::int32_t>(std::strlen(channel));
    ev.datalen = static_cast<std::int32_t>(len);
    ev.channel = const_cast<char*>(channel);
    ev.data = const_cast<void*>(data);
    if (lcm_eventlog_write_event(lcm.lcm, &ev) != 0) ++write_errors;
    // The event's bytes on disk: magic, number, time, two lengths, channel, data.
    const std::uint64_t n = 4 + 8 + 8 + 4 + 4 + static_cast<std::uint64_t>(ev.channellen) + len;
    lcm.bytes += n;
    bytes += n;
    ++lcm_events;
  }
  void line(std::int64_t time_ns, const std::string& text) noexcept {
    rotate_if_full(events);
    if (events.file == nullptr) return;
    const std::int64_t wall = time_ns + offset_ns;
    const std::time_t secs = static_cast<std::time_t>(wall / 1'000'000'000);
    std::tm tm{};
    gmtime_r(&secs, &tm);
    char stamp[48];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &tm);
    const int n =
        std::fprintf(events.file, "%s.%03dZ t=%.3f %s\n", stamp, static_cast<int>((wall / 1'000'000) % 1000),
                     static_cast<double>(time_ns) * 1e-9, text.c_str());
    if (n < 0) {
      ++write_errors;
      return;
    }
    events.bytes += static_cast<std::uint64_t>(n);
    bytes += static_cast<std::uint64_t>(n);
    ++event_lines;
  }

  /// The events a state says compared with the one before: what a post-mortem reads first.
  void state_events(const lcm::ArmStateSnapshot& s) {
    const lcm::ArmStateSnapshot& p = last_state;
    const bool first = !have_state;
    if (first || s.mode != p.mode)
      line(s.time_ns, std::string("mode ") + (first ? "" : mode_name(p.mode)) + (first ? "" : " -> ") +
                          mode_name(s.mode));
    if (first || s.enabled != p.enabled) line(s.time_ns, s.enabled ? "enabled" : "not enabled");
    if (!first && s.bucket_lock != p.bucket_lock)
      line(s.time_ns, s.bucket_lock ? "bucket lock on" : "bucket lock off");
    if (first || s.fault_code != p.fault_code)
      line(s.time_ns, s.fault_code != 0 ? "fault " + std::to_string(s.fault_code) + ": " + s.fault_text.data()
                                        : std::string("no fault"));
    for (std::size_t i = 0; i < 4; ++i) {
      if (!first && s.sensor_health[i] == p.sensor_health[i]) continue;
      const int h = s.sensor_health[i];
      line(s.time_ns,
           std::string("sensor ") + kSensor[i] + " " + (h >= 0 && h <= 6 ? kHealth[h] : "unknown"));
    }
    if (!first && s.plc_state != p.plc_state) line(s.time_ns, "plc state " + std::to_string(s.plc_state));
    if (!first && s.seq != p.seq + 1)
      line(s.time_ns, "state gap: cycles " + std::to_string(p.seq + 1) + ".." + std::to_string(s.seq - 1) +
                          " not logged");
  }
  void status_events(const lcm::TaskStatusSnapshot& s) {
    const bool changed = !have_status || s.state != last_status.state || s.task_seq != last_status.task_seq ||
                         std::strcmp(s.message.data(), last_status.message.data()) != 0;
    if (!changed) return;
    const int st = s.state;
    line(s.time_ns, "task " + std::to_string(s.task_seq) + " kind " + std::to_string(s.kind) + " " +
                        (st >= 0 && st <= 6 ? kTaskState[st] : "unknown") + ": " + s.message.data());
  }
};

SessionLog::SessionLog(const SessionLogOptions& options, lcm::Transport& transport)
    : impl_(std::make_unique<Impl>()) {
  if (options.max_file_bytes == 0 || options.max_total_bytes == 0)
    throw std::runtime_error("the size bounds must be above zero");
  impl_->o = options;
  std::error_code ec;
  fs::create_directories(options.dir, ec);
  if (ec) throw std::runtime_error(options.dir + ": " + ec.message());
  impl_->prefix = (fs::path(options.dir) / ("session-" + utc_stamp("%Y%m%dT%H%M%SZ"))).string();
  impl_->open(impl_->can);
  impl_->open(impl_->lcm);
  impl_->open(impl_->events);
  impl_->enforce_total();
  for (std::size_t i = 0; i < kRawChannels.size(); ++i) {
    if (i == kWireTaskStatus) continue;
    const auto ch = static_cast<std::uint8_t>(i);
    transport.subscribe(kRawChannels[i], [this, ch](std::string_view, std::span<const std::uint8_t> bytes) {
      on_raw(ch, bytes);
    });
  }
}

SessionLog::~SessionLog() {
  stop();
}

std::unique_ptr<can::CanBus> SessionLog::wrap(std::unique_ptr<can::CanBus> bus) {
  return std::make_unique<LoggingBus>(std::move(bus), *this);
}

void SessionLog::start() {
  thread_ = std::thread([this] { run(); });
}

void SessionLog::stop() noexcept {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (impl_ != nullptr && impl_->can.path.size() > 0) {
    Impl::close(impl_->can);
    Impl::close(impl_->lcm);
    Impl::close(impl_->events);
  }
}

void SessionLog::record_frame(const can::CanFrame& frame, std::int64_t time_ns) noexcept {
  if (!frames_.try_push(FrameRecord{frame, time_ns})) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void SessionLog::publish_state(const lcm::ArmStateSnapshot& s) noexcept {
  if (inner_ != nullptr) inner_->publish_state(s);
  if (!states_.try_push(StateRecord{s, clock_ns(CLOCK_MONOTONIC)}))
    dropped_.fetch_add(1, std::memory_order_relaxed);
}

void SessionLog::publish_task_status(const lcm::TaskStatusSnapshot& s) noexcept {
  if (inner_ != nullptr) inner_->publish_task_status(s);
  if (!statuses_.try_push(StatusRecord{s})) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void SessionLog::on_raw(std::uint8_t channel, std::span<const std::uint8_t> bytes) noexcept {
  // The LCM receiver thread (the one producer of raw_): it must not wait for the disk either,
  // or the loop's commands would.
  if (bytes.size() > kRawMaxBytes) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // A RawRecord is 1 KiB: built in place on this (non-real-time) thread's stack.
  RawRecord r;
  r.mono_ns = clock_ns(CLOCK_MONOTONIC);
  r.channel = channel;
  r.len = static_cast<std::uint16_t>(bytes.size());
  std::memcpy(r.data.data(), bytes.data(), bytes.size());
  if (!raw_.try_push(r)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

void SessionLog::run() noexcept {
  auto last_flush = std::chrono::steady_clock::now();
  while (!stop_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    drain(false);
    // A crash loses at most half a second of what reached the writer.
    if (std::chrono::steady_clock::now() - last_flush > std::chrono::milliseconds(500)) {
      impl_->flush();
      last_flush = std::chrono::steady_clock::now();
    }
  }
  drain(true);
  impl_->flush();
}

void SessionLog::drain(bool final) noexcept {
  Impl& w = *impl_;
  try {
    // Frames first: they fix the wall-clock offset when they come before any state.
    FrameRecord f{};
    while (frames_.try_pop(f)) {
      if (!w.have_offset) {
        w.offset_ns = clock_ns(CLOCK_REALTIME) - f.time_ns;
        w.have_offset = true;
        w.line(f.time_ns, std::string("log opened: ") + w.prefix + "-*; rotate at " +
                              std::to_string(w.o.max_file_bytes) + " bytes, total " +
                              std::to_string(w.o.max_total_bytes) + " bytes");
      }
      w.write_frame(f.frame, f.time_ns);
    }
    // States and statuses in the loop's order, raw messages placed by their arrival.
    StateRecord s{};
    while (states_.try_pop(s)) {
      if (!w.have_offset) {
        w.offset_ns = clock_ns(CLOCK_REALTIME) - s.state.time_ns;
        w.have_offset = true;
      }
      exc::arm_state_t msg;
      lcm::to_lcm(s.state, msg);
      w.buffer.resize(static_cast<std::size_t>(msg.getEncodedSize()));
      msg.encode(w.buffer.data(), 0, static_cast<int>(w.buffer.size()));
      w.write_event(lcm::kStateChannel, s.state.time_ns, w.buffer.data(), w.buffer.size());
      w.state_events(s.state);
      w.last_state = s.state;
      w.have_state = true;
      w.last_loop_ns = s.state.time_ns;
      w.last_mono_ns = s.mono_ns;
    }
    StatusRecord st{};
    while (statuses_.try_pop(st)) {
      exc::task_status_t msg;
      lcm::to_lcm(st.status, ++w.status_seq, msg);
      w.buffer.resize(static_cast<std::size_t>(msg.getEncodedSize()));
      msg.encode(w.buffer.data(), 0, static_cast<int>(w.buffer.size()));
      w.write_event(lcm::kTaskStatusChannel, st.status.time_ns, w.buffer.data(), w.buffer.size());
      w.status_events(st.status);
      w.last_status = st.status;
      w.have_status = true;
    }
    RawRecord r{};
    while (raw_.try_pop(r)) {
      // On the loop's time axis: the newest state's time plus how much later the message came
      // (lock-step: the simulated time the loop had reached; in real time the same clock).
      const std::int64_t t =
          w.last_loop_ns + (w.have_state ? std::max<std::int64_t>(0, r.mono_ns - w.last_mono_ns) : 0);
      w.write_event(kRawChannels[r.channel], t, r.data.data(), r.len);
    }
    const std::uint64_t d = dropped_.load(std::memory_order_relaxed);
    if (d != w.reported_drops || (final && d > 0)) {
      if (d != w.reported_drops)
        w.line(w.last_loop_ns, "log: " + std::to_string(d - w.reported_drops) +
                                   " records dropped (ring full), " + std::to_string(d) + " in all");
      w.reported_drops = d;
    }
    if (final)
      w.line(w.last_loop_ns, "log closed: " + std::to_string(w.can_frames.load()) + " CAN frames, " +
                                 std::to_string(w.lcm_events.load()) + " LCM events, " + std::to_string(d) +
                                 " dropped");
  } catch (const std::exception&) {
    ++w.write_errors;  // an allocation failed: the next drain tries again
  }
}

SessionLogCounts SessionLog::counts() const noexcept {
  SessionLogCounts c;
  c.can_frames = impl_->can_frames.load();
  c.lcm_events = impl_->lcm_events.load();
  c.event_lines = impl_->event_lines.load();
  c.dropped = dropped_.load();
  c.write_errors = impl_->write_errors.load();
  c.files_opened = impl_->files_opened.load();
  c.files_deleted = impl_->files_deleted.load();
  c.bytes = impl_->bytes.load();
  return c;
}

std::string SessionLog::summary() const {
  const SessionLogCounts c = counts();
  return "session log " + impl_->prefix + "-*: " + std::to_string(c.can_frames) + " CAN frames, " +
         std::to_string(c.lcm_events) + " LCM events, " + std::to_string(c.event_lines) + " event lines, " +
         std::to_string(c.bytes) + " bytes in " + std::to_string(c.files_opened) + " files (" +
         std::to_string(c.files_deleted) + " deleted by the total bound), dropped " +
         std::to_string(c.dropped) + ", write errors " + std::to_string(c.write_errors);
}

std::unique_ptr<SessionLog> open_session_log(const Options& o, lcm::Transport& transport,
                                             std::unique_ptr<can::CanBus>& bus) {
  SessionLogOptions so;
  so.dir = o.log_dir;
  so.max_file_bytes = static_cast<std::uint64_t>(o.log_max_file_mb * 1024.0 * 1024.0);
  so.max_total_bytes = static_cast<std::uint64_t>(o.log_max_total_mb * 1024.0 * 1024.0);
  auto log = std::make_unique<SessionLog>(so, transport);
  bus = log->wrap(std::move(bus));
  return log;
}

std::int64_t LoggingBus::now_ns() const noexcept {
  can::TimeSource* t = inner_->own_time();
  return t != nullptr ? t->now_ns() : can::monotonic_time().now_ns();
}

can::IoStatus LoggingBus::send(const can::CanFrame& frame) noexcept {
  const can::IoStatus s = inner_->send(frame);
  if (s == can::IoStatus::kOk) log_.record_frame(frame, now_ns());
  return s;
}

can::IoStatus LoggingBus::receive(can::CanFrame& frame, std::int64_t timeout_ns) noexcept {
  const can::IoStatus s = inner_->receive(frame, timeout_ns);
  if (s == can::IoStatus::kOk)
    log_.record_frame(frame, frame.timestamp_ns != 0 ? frame.timestamp_ns : now_ns());
  return s;
}

std::size_t LoggingBus::drain(std::span<can::CanFrame> out) noexcept {
  const std::size_t n = inner_->drain(out);
  for (std::size_t i = 0; i < n; ++i)
    log_.record_frame(out[i], out[i].timestamp_ns != 0 ? out[i].timestamp_ns : now_ns());
  return n;
}

}  // namespace exc::daemon
