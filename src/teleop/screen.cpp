// exc-teleop's status view (see screen.hpp).
#include "screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace exc::teleop {
namespace {

std::string fit(std::string s) {
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';  // ASCII only
  s.resize(kScreenCols, ' ');
  return s;
}

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}

constexpr double kX0 = -2.0, kX1 = 11.0, kZ0 = -5.0, kZ1 = 7.0;

struct Canvas {
  int rows, cols;
  std::vector<std::string> cells;
  Canvas(int r, int c)
      : rows(r), cols(c), cells(static_cast<std::size_t>(r), std::string(static_cast<std::size_t>(c), ' ')) {}
  [[nodiscard]] double col_of(double x) const { return (x - kX0) / (kX1 - kX0) * (cols - 1); }
  [[nodiscard]] double row_of(double z) const { return (kZ1 - z) / (kZ1 - kZ0) * (rows - 1); }
  void put(double x, double z, char c) {
    if (!std::isfinite(x) || !std::isfinite(z)) return;
    const long col = std::lround(col_of(x)), row = std::lround(row_of(z));
    if (row < 0 || row >= rows || col < 0 || col >= cols) return;
    cells[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)] = c;
  }
  void line(double xa, double za, double xb, double zb, char c) {
    if (!std::isfinite(xa) || !std::isfinite(za) || !std::isfinite(xb) || !std::isfinite(zb)) return;
    const double dc = std::abs(col_of(xb) - col_of(xa)), dr = std::abs(row_of(zb) - row_of(za));
    const int n = std::clamp(static_cast<int>(std::ceil(2 * std::max(dc, dr))), 1, 4000);
    for (int i = 0; i <= n; ++i) {
      const double f = static_cast<double>(i) / n;
      put(xa + f * (xb - xa), za + f * (zb - za), c);
    }
  }
};

}  // namespace

bool elbow_from_state(double theta1, double theta2, double stick_end_x, double stick_end_z, double& x,
                      double& z) {
  // Eq. (2): P = l1 a + l2 b with a = (cos t1, sin t1), b = (sin t12, -cos t12), t12 = t1 + t2 - pi/2;
  // the determinant of [a b] is -sin(t2).
  const double det = -std::sin(theta2);
  if (!(std::abs(det) > 0.05) || !std::isfinite(stick_end_x) || !std::isfinite(stick_end_z)) return false;
  const double t12 = theta1 + theta2 - M_PI / 2;
  const double bx = std::sin(t12), bz = -std::cos(t12);
  const double l1 = (stick_end_x * bz - stick_end_z * bx) / det;
  if (!(l1 > 0) || !std::isfinite(l1)) return false;
  x = l1 * std::cos(theta1);
  z = l1 * std::sin(theta1);
  return true;
}

std::vector<std::string> render_side_view(const StatusModel& model, int rows, int cols) {
  Canvas c(rows, cols);
  // The soil first, so everything else draws over it.
  const auto& soil = model.soil();
  for (auto it = soil.begin(); it != soil.end(); ++it) {
    const auto next = std::next(it);
    const double x = it->first * StatusModel::kSoilBinM;
    // A profile is a surface: joined; samples under the tip only where they lie close together.
    if (next != soil.end() && (model.soil_is_profile() || next->first - it->first <= 3))
      c.line(x, it->second, next->first * StatusModel::kSoilBinM, next->second, '~');
    else
      c.put(x, it->second, '~');
  }
  for (const auto& [x, z] : model.trail()) c.put(x, z, '.');
  c.put(0.0, 0.0, 'H');  // the boom foot pin (S0's origin), on the machine
  c.line(-1.6, -0.8, 0.4, -0.8, '_');
  if (const auto& s = model.state()) {
    double ex = 0, ez = 0;
    if (elbow_from_state(s->theta[0], s->theta[1], s->stick_end_x, s->stick_end_z, ex, ez)) {
      c.line(0, 0, ex, ez, '#');
      c.line(ex, ez, s->stick_end_x, s->stick_end_z, '=');
      c.put(ex, ez, 'o');
    } else {
      c.line(0, 0, s->stick_end_x, s->stick_end_z, '#');
    }
    c.line(s->stick_end_x, s->stick_end_z, s->tip_x, s->tip_z, '%');
    c.put(s->stick_end_x, s->stick_end_z, 'o');
    c.put(s->tip_x, s->tip_z, 'V');
    c.put(0.0, 0.0, 'H');
  }
  // The scale, bottom right.
  const std::string scale = format(" x %.0f..%.0f m, z %.0f..%.0f m ", kX0, kX1, kZ0, kZ1);
  if (rows > 0 && static_cast<int>(scale.size()) < cols)
    c.cells.back().replace(static_cast<std::size_t>(cols) - scale.size(), scale.size(), scale);
  return c.cells;
}

std::vector<std::string> render_frame(const FrameInput& in) {
  std::vector<std::string> f;
  f.reserve(kScreenRows);
  const StatusModel& m = in.model;
  const Station& st = in.station;
  const auto& state = m.state();
  const double age = m.link_age_s(in.now_ns);
  const LinkHealth link = m.link(in.now_ns);
  const std::string session =
      in.stream.session().heard()
          ? format("%08llx",
                   static_cast<unsigned long long>(in.stream.session().session_id()) & 0xffffffffULL)
          : std::string("--------");
  f.push_back(format("exc-teleop %-.14s  session %s  link %s %s  tx %llu  task tx %llu", in.client_id.c_str(),
                     session.c_str(), to_string(link), age < 0 ? "-" : format("%.2fs", age).c_str(),
                     static_cast<unsigned long long>(in.stream.teleop_sent()),
                     static_cast<unsigned long long>(in.stream.tasks_sent())));
  if (state) {
    static const char* const plc[] = {"neutral", "enabled", "WATCHDOG", "E-STOP"};
    const auto& tk = m.task();
    f.push_back(format("daemon %-16s %-8s lock %-3s PLC %-8s control %s", mode_name(state->mode),
                       state->enabled ? "ENABLED" : "disabled", state->bucket_lock ? "ON" : "off",
                       state->plc_state >= 0 && state->plc_state < 4 ? plc[state->plc_state] : "?",
                       tk ? (tk->control_client.empty() ? "nobody" : tk->control_client.c_str()) : "?"));
    f.push_back(format("joints boom %+.3f stick %+.3f bucket %+.3f rad  tip x %+.2f z %+.2f m",
                       state->theta[0], state->theta[1], state->theta[2], state->tip_x, state->tip_z));
    f.push_back(format("       bucket angle %+.3f rad   duty %+.2f %+.2f %+.2f   dropped %lld",
                       state->bucket_angle, state->duty[0], state->duty[1], state->duty[2],
                       static_cast<long long>(state->commands_dropped)));
  } else {
    f.push_back(format("daemon: no EXC_STATE yet (nothing is sent before the daemon is heard)"));
    f.push_back("joints -");
    f.push_back("");
  }
  const TeleopSample& sent = in.stream.last_sent();
  // The station's lock is what it asks for; the daemon holds the bucket (Eq. 15) only in cycles
  // where a controller moves the arm, so "asked" and the daemon's "lock off" are both true.
  const char* lock = !st.bucket_lock() ? "" : state && state->bucket_lock ? "LOCK held " : "lock asked ";
  f.push_back(format("input  %-9s %s %-11s speed %3.0f%%  axes %+.2f %+.2f %+.2f  %s%s",
                     st.mode() == exc::lcm::TeleopMode::kJoint ? "JOINT" : "CARTESIAN",
                     to_string(st.pattern()), sent.deadman ? "DEADMAN on" : "deadman off", st.speed() * 100,
                     sent.axes[0], sent.axes[1], sent.axes[2], lock,
                     st.waiting_for_centre() ? "centre sticks" : ""));
  // The task row names the automation task (its progress comes under the newest command about it:
  // a PAUSE, a RESUME), the command beside it; the reason gets a full-width row of its own.
  if (const auto& tk = m.task(); tk && tk->kind != 0) {
    const StatusModel::Automation a = m.automation();
    const bool about_task = a.kind != 0;
    const std::int8_t kind = about_task ? a.kind : tk->kind;
    const long long seq = static_cast<long long>(about_task ? a.seq : tk->task_seq);
    std::string cmd;
    if (about_task) {
      cmd =
          format("   last command %s #%lld", task_kind_name(tk->kind), static_cast<long long>(tk->task_seq));
    }
    f.push_back(format("task   %s #%lld %s %3.0f%%%s", task_kind_name(kind), seq,
                       m.task_paused() ? "PAUSED" : task_state_name(tk->state), tk->progress * 100,
                       cmd.c_str()));
    const char* hint =
        tk->state == exc::task_status_t::STATE_FAILED || tk->state == exc::task_status_t::STATE_REJECTED
            ? operator_hint(tk->message)
            : "";
    f.push_back(format("       %s%s%s", tk->message.c_str(), *hint ? " - " : "", hint));
  } else {
    f.push_back(m.task() ? "task   none" : "task   no EXC_TASK_STATUS yet");
    f.push_back("");
  }
  // A latched fault needs an enable once its cause is gone; a stop latches nothing and names
  // what the operator can do (the deadman, an enable), so it is not shown as a fault.
  if (state && stop_kind(*state) == StopKind::kLatched) {
    f.push_back(format("fault  LATCHED %d: %s", state->fault_code, state->fault_text.data()));
  } else if (state && stop_kind(*state) == StopKind::kStop) {
    const char* hint = operator_hint(state->fault_text_view());
    f.push_back(format("stop   %s%s%s", state->fault_text.data(), *hint ? " - " : "", hint));
  } else if (!m.acting_limit().empty()) {
    // Nothing stops the arm, but a limit changed what the sticks asked for (EXC_GUIDANCE): a lever
    // held at a soft limit moves nothing, and the view says why.
    f.push_back(format("limit  %s: the command is held there", m.acting_limit().c_str()));
  } else {
    f.push_back("fault  none");
  }
  const int view_rows = kScreenRows - 11;
  std::vector<std::string> view = render_side_view(m, view_rows, kScreenCols);
  const std::string caption = format("side view (S0) | input: %s", in.input_name.c_str());
  view.front().replace(0, std::min(caption.size(), view.front().size()), caption, 0,
                       std::min(caption.size(), view.front().size()));
  for (std::string& row : view) f.push_back(std::move(row));
  f.push_back(st.prompt_open() ? format(":%s_", st.prompt().c_str()) : format("> %s", st.message().c_str()));
  f.push_back(KeyboardSticks::help());
  f.push_back(KeyboardSticks::help_tasks());
  for (std::string& row : f) row = fit(std::move(row));
  return f;
}

std::string TerminalScreen::update(const std::vector<std::string>& frame) {
  std::string out;
  if (shown_.empty()) out = "\033[?25l\033[2J";  // hide the cursor, clear once
  for (std::size_t r = 0; r < frame.size(); ++r) {
    if (r < shown_.size() && shown_[r] == frame[r]) continue;
    out += "\033[" + std::to_string(r + 1) + ";1H" + frame[r];
  }
  shown_ = frame;
  return out;
}

std::string TerminalScreen::leave() const {
  return "\033[" + std::to_string(shown_.size() + 1) + ";1H\033[?25h\r\n";
}

}  // namespace exc::teleop
