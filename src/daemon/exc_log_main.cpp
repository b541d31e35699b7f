// exc-log: turns a session log of `excavatord --log DIR` (session_log.hpp) into one CSV per
// channel and the plots of plot_log.py, for a post-mortem.
//
//   exc-log DIR [--session NAME] [--out OUT] [--no-plots]
//
// NAME is a session's prefix ("session-20261225T101500Z"; default: the newest in DIR); its parts
// are read in order (rotated files, -0000, -0001, ...). OUT (default DIR/NAME) gets state.csv
// (EXC_STATE), task_status.csv, teleop.csv, task.csv, reply.csv, sim_truth.csv (a simulated
// machine's truth; soil_profile.csv its soil at the first and last truth and when each dig or
// grade ended), can.csv (every frame, the candump
// lines) and events.txt (the parts joined), then OUT/*.png through plot_log.py. Each CSV's first column is
// the loop's time in seconds (the state's and the truth's own stamps; the event time for the others). Prints
// how many rows went into each file. Exit: 0 done, 2 a usage error, no such session or an unreadable file, 1
// plots requested but not drawn.
#include <lcm/eventlog.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "exc/arm_state_t.hpp"
#include "exc/can/candump.hpp"
#include "exc/command_reply_t.hpp"
#include "exc/core/run_program.hpp"
#include "exc/sim_truth_t.hpp"
#include "exc/task_cmd_t.hpp"
#include "exc/task_status_t.hpp"
#include "exc/teleop_cmd_t.hpp"
#include "exc_cli.hpp"

#ifndef EXC_LOG_PLOT_SCRIPT
#define EXC_LOG_PLOT_SCRIPT ""
#endif
#ifndef EXC_LOG_INSTALLED_PLOT_SCRIPT
#define EXC_LOG_INSTALLED_PLOT_SCRIPT ""
#endif

namespace {

namespace fs = std::filesystem;

/// The parts of one stream of a session, in order.
std::vector<fs::path> parts(const fs::path& dir, const std::string& session, const std::string& kind,
                            const std::string& ext) {
  std::vector<fs::path> out;
  const std::string head = session + "-" + kind + "-";
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(head, 0) == 0 && n.size() > ext.size() && n.ends_with("." + ext)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The newest session in dir (the names sort by their UTC start).
std::string newest_session(const fs::path& dir) {
  std::string best;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    const std::size_t cut = n.find("-lcm-");
    if (n.rfind("session-", 0) == 0 && cut != std::string::npos) best = std::max(best, n.substr(0, cut));
  }
  return best;
}

/// One CSV file, written with stdio (numbers at full precision: %.9g).
class Csv {
 public:
  Csv(const fs::path& path, const std::string& header) : path_(path) {
    f_ = std::fopen(path.c_str(), "w");
    if (f_ == nullptr) throw std::runtime_error(path.string() + ": cannot be written");
    std::fprintf(f_, "%s\n", header.c_str());
  }
  ~Csv() {
    if (f_ != nullptr) std::fclose(f_);
  }
  Csv(const Csv&) = delete;
  Csv& operator=(const Csv&) = delete;
  Csv& num(double v) {
    std::fprintf(f_, "%s%.9g", first_ ? "" : ",", v);
    first_ = false;
    return *this;
  }
  Csv& text(const std::string& s) {
    std::string q = s;  // quoted as RFC 4180: a comma or quote in a reason stays in its field
    std::size_t at = 0;
    while ((at = q.find('"', at)) != std::string::npos) {
      q.insert(at, "\"");
      at += 2;
    }
    std::fprintf(f_, "%s\"%s\"", first_ ? "" : ",", q.c_str());
    first_ = false;
    return *this;
  }
  void end() {
    std::fputc('\n', f_);
    first_ = true;
    ++rows_;
  }
  [[nodiscard]] long rows() const { return rows_; }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  std::FILE* f_ = nullptr;
  bool first_ = true;
  long rows_ = 0;
};

template <class T>
bool decode(const lcm_eventlog_event_t& ev, T& msg) {
  return msg.decode(ev.data, 0, ev.datalen) == ev.datalen;
}

struct Tables {
  Csv state, status, teleop, task, reply, truth;
  long undecodable = 0;
  std::map<std::string, long> other;
  exc::sim_truth_t first_truth, last_truth;  // the soil before and after (soil_profile.csv)
  bool have_truth = false;
  // The soil when each dig or grade ended ("dig_7", the truth then): the cut and the grade of
  // that task, not of whatever came after it.
  std::vector<std::pair<std::string, exc::sim_truth_t>> task_ends;
  explicit Tables(const fs::path& out)
      : state(
            out / "state.csv",
            "time_s,seq,mode,enabled,bucket_lock,fault_code,theta_boom_rad,theta_stick_rad,theta_bucket_rad,"
            "omega_boom_rad_s,omega_stick_rad_s,omega_bucket_rad_s,tip_x_m,tip_z_m,bucket_angle_rad,"
            "duty_boom,duty_stick,duty_bucket,cycle_time_s,lateness_max_s,overrun_count,fault_text"),
        status(out / "task_status.csv", "time_s,seq,task_seq,kind,state,progress,message"),
        teleop(out / "teleop.csv", "log_time_s,seq,client_id,mode,axis0,axis1,axis2,bucket_lock,deadman"),
        task(out / "task.csv", "log_time_s,seq,client_id,kind,params"),
        reply(out / "reply.csv", "time_s,client_id,channel,seq,kind,result,reason"),
        truth(out / "sim_truth.csv",
              "time_s,seq,theta_boom_rad,theta_stick_rad,theta_bucket_rad,omega_boom_rad_s,omega_stick_rad_s,"
              "omega_bucket_rad_s,tip_x_m,tip_z_m,bucket_angle_rad,tip_depth_m,bucket_fill_fraction") {}

  void add(const lcm_eventlog_event_t& ev, std::int64_t t0_us) {
    const std::string ch(ev.channel, static_cast<std::size_t>(ev.channellen));
    const double log_t = static_cast<double>(ev.timestamp - t0_us) * 1e-6;
    if (ch == "EXC_STATE") {
      exc::arm_state_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      state.num(static_cast<double>(m.time_ns) * 1e-9).num(static_cast<double>(m.seq)).num(m.mode);
      state.num(m.enabled).num(m.bucket_lock).num(m.fault_code);
      for (double v : m.theta) state.num(v);
      for (double v : m.omega) state.num(v);
      state.num(m.tip_x).num(m.tip_z).num(m.bucket_angle);
      for (double v : m.duty) state.num(v);
      state.num(m.cycle_time_s)
          .num(m.lateness_max_s)
          .num(static_cast<double>(m.overrun_count))
          .text(m.fault_text);
      state.end();
    } else if (ch == "EXC_TASK_STATUS") {
      exc::task_status_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      status.num(static_cast<double>(m.time_ns) * 1e-9).num(static_cast<double>(m.seq));
      status.num(static_cast<double>(m.task_seq)).num(m.kind).num(m.state).num(m.progress).text(m.message);
      status.end();
      const bool ended = m.state == exc::task_status_t::STATE_SUCCEEDED ||
                         m.state == exc::task_status_t::STATE_FAILED ||
                         m.state == exc::task_status_t::STATE_CANCELLED;
      if (ended && have_truth &&
          (m.kind == exc::task_cmd_t::KIND_DIG || m.kind == exc::task_cmd_t::KIND_GRADE))
        task_ends.emplace_back(std::string(m.kind == exc::task_cmd_t::KIND_DIG ? "dig_" : "grade_") +
                                   std::to_string(task_ends.size() + 1),
                               last_truth);
    } else if (ch == "EXC_TELEOP") {
      exc::teleop_cmd_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      teleop.num(log_t).num(static_cast<double>(m.seq)).text(m.client_id).num(m.mode);
      for (double v : m.axes) teleop.num(v);
      teleop.num(m.bucket_lock).num(m.deadman);
      teleop.end();
    } else if (ch == "EXC_TASK") {
      exc::task_cmd_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      std::string params;
      for (double v : m.params) {
        char b[32];
        std::snprintf(b, sizeof b, "%s%.9g", params.empty() ? "" : " ", v);
        params += b;
      }
      task.num(log_t).num(static_cast<double>(m.seq)).text(m.client_id).num(m.kind).text(params);
      task.end();
    } else if (ch == "EXC_REPLY") {
      exc::command_reply_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      reply.num(static_cast<double>(m.time_ns) * 1e-9).text(m.client_id).text(m.channel);
      reply.num(static_cast<double>(m.seq)).num(m.kind).num(m.result).text(m.reason);
      reply.end();
    } else if (ch == "EXC_SIM_TRUTH") {
      exc::sim_truth_t m;
      if (!decode(ev, m)) return (void)++undecodable;
      truth.num(static_cast<double>(m.time_ns) * 1e-9).num(static_cast<double>(m.seq));
      for (double v : m.theta) truth.num(v);
      for (double v : m.omega) truth.num(v);
      truth.num(m.tip_x).num(m.tip_z).num(m.bucket_angle).num(m.tip_depth).num(m.bucket_fill_fraction);
      truth.end();
      if (!have_truth) first_truth = m;
      last_truth = m;
      have_truth = true;
    } else {
      ++other[ch];
    }
  }
};

/// The CAN parts into can.csv: time from the first frame, id, length, data; returns the rows.
long can_csv(const std::vector<fs::path>& files, const fs::path& out, long& malformed) {
  Csv csv(out, "time_s,id,extended,error,len,data");
  std::int64_t t0 = -1;
  for (const fs::path& p : files) {
    std::ifstream in(p);
    if (!in) throw std::runtime_error(p.string() + ": cannot be read");
    std::string line;
    while (std::getline(in, line)) {
      exc::can::CandumpRecord r;
      const exc::can::CandumpParse parse = exc::can::parse_candump_line(line, r);
      if (parse.kind == exc::can::CandumpLineKind::kMalformed) ++malformed;
      if (parse.kind != exc::can::CandumpLineKind::kFrame) continue;
      if (t0 < 0) t0 = r.frame.timestamp_ns;
      char id[16], data[20] = "";
      std::snprintf(id, sizeof id, "%X", r.frame.id);
      for (int i = 0; i < r.frame.len; ++i)
        std::snprintf(data + 2 * i, 3, "%02X", r.frame.data[static_cast<std::size_t>(i)]);
      csv.num(static_cast<double>(r.frame.timestamp_ns - t0) * 1e-9).text(id).num(r.frame.extended);
      csv.num(r.frame.error).num(r.frame.len).text(data);
      csv.end();
    }
  }
  return csv.rows();
}

std::string plot_script() {
  std::error_code ec;
  if (const char* env = std::getenv("EXC_LOG_PLOT_SCRIPT"); env != nullptr && *env != '\0') return env;
  for (const char* c : {EXC_LOG_PLOT_SCRIPT, EXC_LOG_INSTALLED_PLOT_SCRIPT})
    if (*c != '\0' && fs::is_regular_file(c, ec)) return c;
  return "";
}

int run(const std::string& dir_arg, std::string session, std::string out_arg, bool plots) {
  const fs::path dir(dir_arg);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    std::cerr << "exc-log: " << dir_arg << ": not a directory\n";
    return exc::cli::kExitUsage;
  }
  if (session.empty()) session = newest_session(dir);
  const std::vector<fs::path> lcm_parts = parts(dir, session, "lcm", "lcmlog");
  if (session.empty() || lcm_parts.empty()) {
    std::cerr << "exc-log: " << dir_arg << ": no session log" << (session.empty() ? "" : " named " + session)
              << " (files session-<UTC start>-lcm-NNNN.lcmlog, written by excavatord --log)\n";
    return exc::cli::kExitUsage;
  }
  const fs::path out = out_arg.empty() ? dir / session : fs::path(out_arg);
  fs::create_directories(out);
  long events = 0;
  {
    Tables t(out);
    std::int64_t t0_us = -1;
    for (const fs::path& p : lcm_parts) {
      lcm_eventlog_t* log = lcm_eventlog_create(p.c_str(), "r");
      if (log == nullptr) {
        std::cerr << "exc-log: " << p.string() << ": cannot be read\n";
        return exc::cli::kExitUsage;
      }
      // A file cut short (the daemon killed mid-write) ends at its last whole event.
      while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
        if (t0_us < 0) t0_us = ev->timestamp;
        t.add(*ev, t0_us);
        ++events;
        lcm_eventlog_free_event(ev);
      }
      lcm_eventlog_destroy(log);
    }
    if (t.have_truth) {
      // The simulated soil's surface at the first and the last truth: the cut and the grade.
      std::string header = "x_m,z_first_m,z_last_m";
      for (const auto& [name, truth] : t.task_ends) header += ",z_after_" + name + "_m";
      Csv soil(out / "soil_profile.csv", header);
      for (std::size_t k = 0; k < 64; ++k) {
        soil.num(t.last_truth.soil_profile_x0 + static_cast<double>(k) * t.last_truth.soil_profile_dx);
        soil.num(t.first_truth.soil_profile_z[k]).num(t.last_truth.soil_profile_z[k]);
        for (const auto& [name, truth] : t.task_ends) soil.num(truth.soil_profile_z[k]);
        soil.end();
      }
    }
    for (const Csv* c : {&t.state, &t.status, &t.teleop, &t.task, &t.reply, &t.truth})
      std::cout << c->path().filename().string() << ": " << c->rows() << " rows\n";
    for (const auto& [ch, n] : t.other) std::cout << "(" << ch << ": " << n << " events, no table)\n";
    if (t.undecodable > 0) std::cout << "undecodable events: " << t.undecodable << "\n";
  }
  long malformed = 0;
  const long frames = can_csv(parts(dir, session, "can", "log"), out / "can.csv", malformed);
  std::cout << "can.csv: " << frames << " rows"
            << (malformed > 0 ? ", malformed lines " + std::to_string(malformed) : "") << "\n";
  {
    std::ofstream ev(out / "events.txt");
    for (const fs::path& p : parts(dir, session, "events", "txt")) ev << std::ifstream(p).rdbuf();
  }
  std::cout << "session " << session << ": " << lcm_parts.size() << " LCM file(s), " << events
            << " events; CSV in " << out.string() << "\n";
  if (!plots) return 0;
  const std::string script = plot_script();
  if (script.empty()) {
    std::cerr << "exc-log: plot_log.py not found: no plots\n";
    return 1;
  }
  const std::string python = fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
  const exc::core::ProgramResult r = exc::core::run_program({python, script, out.string()});  // no shell
  if (!r.ok()) {
    std::cerr << "exc-log: plot_log.py failed (status " << r.exit_code << ")\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return exc::cli::run_main("exc-log", [&] {
    CLI::App app;
    exc::cli::configure(app, "exc-log");
    app.description(
        "Turns a session log of excavatord --log DIR into one CSV per channel (state, task status, "
        "teleop, task, reply, sim truth, CAN frames) and plots.");
    std::string dir, session, out;
    bool no_plots = false;
    app.add_option("DIR", dir, "the --log directory")->required();
    exc::cli::add_text(app, "--session", session, "NAME", "the session (default: the newest in DIR)");
    exc::cli::add_text(app, "--out", out, "OUT", "where the CSV and PNG files go (default: DIR/NAME)");
    exc::cli::add_switch(app, "--no-plots", no_plots, "CSV only");
    if (const int rc = exc::cli::parse_or_exit(app, argc, argv, "exc-log"); rc >= 0) return rc;
    return run(dir, session, out, !no_plots);
  });
}
