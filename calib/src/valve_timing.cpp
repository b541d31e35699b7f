// exc-fit-joints fit-timing (exc/calib/valve_timing.hpp): the timing data file, the valve model,
// the fit and the machine file it writes.
#include "exc/calib/valve_timing.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <sstream>

#include "exc/core/arm_model.hpp"

namespace exc::calib {
namespace {

constexpr const char* kJointNames[3] = {"boom", "stick", "bucket"};
constexpr const char* kDirNames[2] = {"positive", "negative"};
constexpr const char* kColumns[] = {"t_s",         "phi_boom_rad", "phi_stick_rad", "phi_bucket_rad",
                                    "phi_cab_rad", "duty_boom",    "duty_stick",    "duty_bucket",
                                    "run",         "fault"};
constexpr std::size_t kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);

std::string fmt(double v, int digits = 3) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

double play(double out, double in, double width) {
  const double h = 0.5 * width;
  if (in > out + h) return in - h;
  if (in < out - h) return in + h;
  return out;
}

// The parameters a direction is fitted over, with their bounds.
// The load's mode (wn, zeta): the arm on its oil columns between the flow and the joint's speed
// (the boom rings at 1-2 Hz); where the data do not show one it goes fast and drops out.
constexpr std::size_t kNumParams = 8;
struct Params {
  double dead_time_s, lag_s, deadzone, hysteresis, gain, exponent, wn_rad_s, zeta;
};
// The mode is held underdamped (zeta <= 0.5, the arm's oil-column mode is lightly damped): a
// well-damped second-order stage would imitate a dead time and take its place.
constexpr Params kLo{0.0, 0.005, 0.0, 0.0, 0.02, 0.7, 4.0, 0.03};
constexpr Params kHi{0.3, 0.6, 0.8, 0.2, 50.0, 2.5, 150.0, 0.5};
using ParamArray = std::array<double, kNumParams>;

ParamArray as_array(const Params& p) {
  return {p.dead_time_s, p.lag_s, p.deadzone, p.hysteresis, p.gain, p.exponent, p.wn_rad_s, p.zeta};
}
Params from_array(const ParamArray& a) {
  return {a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]};
}
Params clamp(const Params& p) {
  const auto a = as_array(p), lo = as_array(kLo), hi = as_array(kHi);
  ParamArray c{};
  for (std::size_t i = 0; i < kNumParams; ++i) c[i] = std::clamp(a[i], lo[i], hi[i]);
  if (p.wn_rad_s == 0.0) c[6] = 0.0;  // no load mode (a fit without it)
  return from_array(c);
}

// Nelder-Mead over the coordinates `free` (indices into Params), each scaled by `scale`.
Params nelder_mead(const std::function<double(const Params&)>& cost, Params start,
                   const std::vector<int>& free, const ParamArray& scale, int iterations) {
  const std::size_t n = free.size();
  auto point = [&](const std::vector<double>& x) {
    ParamArray a = as_array(start);
    for (std::size_t i = 0; i < n; ++i) a[static_cast<std::size_t>(free[i])] = x[i];
    return clamp(from_array(a));
  };
  std::vector<std::vector<double>> simplex(n + 1, std::vector<double>(n));
  const ParamArray a0 = as_array(start);
  for (std::size_t k = 0; k <= n; ++k)
    for (std::size_t i = 0; i < n; ++i)
      simplex[k][i] = a0[static_cast<std::size_t>(free[i])] +
                      (k == i + 1 ? scale[static_cast<std::size_t>(free[i])] : 0.0);
  std::vector<double> f(n + 1);
  for (std::size_t k = 0; k <= n; ++k) f[k] = cost(point(simplex[k]));
  for (int it = 0; it < iterations; ++it) {
    std::vector<std::size_t> order(n + 1);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f[a] < f[b]; });
    const std::size_t best = order[0], worst = order[n], second = order[n - 1];
    if (std::abs(f[worst] - f[best]) <= 1e-10 * (std::abs(f[best]) + 1e-12)) break;
    std::vector<double> c(n, 0.0);
    for (std::size_t k = 0; k <= n; ++k)
      if (k != worst)
        for (std::size_t i = 0; i < n; ++i) c[i] += simplex[k][i] / static_cast<double>(n);
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = c[i] + t * (simplex[worst][i] - c[i]);
      return x;
    };
    const std::vector<double> xr = along(-1.0);
    const double fr = cost(point(xr));
    if (fr < f[best]) {
      const std::vector<double> xe = along(-2.0);
      const double fe = cost(point(xe));
      if (fe < fr) {
        simplex[worst] = xe;
        f[worst] = fe;
      } else {
        simplex[worst] = xr;
        f[worst] = fr;
      }
    } else if (fr < f[second]) {
      simplex[worst] = xr;
      f[worst] = fr;
    } else {
      const std::vector<double> xc = along(fr < f[worst] ? -0.5 : 0.5);
      const double fc = cost(point(xc));
      if (fc < std::min(fr, f[worst])) {
        simplex[worst] = xc;
        f[worst] = fc;
      } else {
        for (std::size_t k = 0; k <= n; ++k) {
          if (k == best) continue;
          for (std::size_t i = 0; i < n; ++i)
            simplex[k][i] = simplex[best][i] + 0.5 * (simplex[k][i] - simplex[best][i]);
          f[k] = cost(point(simplex[k]));
        }
      }
    }
  }
  const std::size_t best = static_cast<std::size_t>(std::min_element(f.begin(), f.end()) - f.begin());
  return point(simplex[best]);
}

// One excitation prepared for the fit: its samples' times, duty on the joint, raw theta and the
// measured windowed speed (NaN where the window leaves the excitation).
struct Excitation {
  int run = 0;
  bool staircase = false;
  double first_duty = 0.0, peak_duty = 0.0;
  std::vector<double> t, duty, theta, speed;
  std::array<double, 3> start_theta{};
};

std::vector<double> windowed(const std::vector<double>& t, const std::vector<double>& theta, int w) {
  const auto n = static_cast<int>(t.size());
  std::vector<double> out(t.size(), std::numeric_limits<double>::quiet_NaN());
  for (int i = w; i + w < n; ++i) {
    const auto a = static_cast<std::size_t>(i - w), b = static_cast<std::size_t>(i + w);
    out[static_cast<std::size_t>(i)] = (theta[b] - theta[a]) / (t[b] - t[a]);
  }
  return out;
}

// The model's windowed speed for an excitation: the model's angle (its speed integrated from the
// first sample's measured angle) differenced like the data.
std::vector<double> model_windowed(const Params& p, const core::JointModel& model, double sign,
                                   const Excitation& e, int w) {
  core::ValveDirectionTiming tm;
  tm.dead_time_s = p.dead_time_s;
  tm.lag_s = p.lag_s;
  tm.deadzone = p.deadzone;
  tm.hysteresis = p.hysteresis;
  const std::vector<double> v =
      simulate_valve_speed(tm, p.gain, p.exponent, model, sign, e.t, e.duty, e.theta, p.wn_rad_s, p.zeta);
  std::vector<double> th(v.size(), 0.0);
  for (std::size_t i = 1; i < v.size(); ++i)
    th[i] = th[i - 1] + 0.5 * (v[i] + v[i - 1]) * (e.t[i] - e.t[i - 1]);
  return windowed(e.t, th, w);
}

double sum_sq(const Params& p, const core::JointModel& model, double sign, const std::vector<Excitation>& ex,
              int w, std::size_t* count = nullptr) {
  double s = 0.0;
  std::size_t n = 0;
  for (const Excitation& e : ex) {
    const std::vector<double> m = model_windowed(p, model, sign, e, w);
    for (std::size_t i = 0; i < m.size(); ++i) {
      if (!std::isfinite(e.speed[i]) || !std::isfinite(m[i])) continue;
      const double r = m[i] - e.speed[i];
      s += r * r;
      ++n;
    }
  }
  if (count != nullptr) *count = n;
  return s;
}

}  // namespace

std::vector<double> simulate_valve_speed(const core::ValveDirectionTiming& tm, double gain, double exponent,
                                         const core::JointModel& model, double sign,
                                         const std::vector<double>& t_s, const std::vector<double>& duty,
                                         const std::vector<double>& theta, double wn_rad_s, double zeta) {
  const std::size_t n = t_s.size();
  std::vector<double> out(n, 0.0);
  if (n == 0) return out;
  // The pilot and its target per sample interval (the duty is constant from one sample to the next).
  std::vector<double> target(n, 0.0);
  double pilot = 0.0;
  const double dz = std::clamp(tm.deadzone, 0.0, 0.95);
  for (std::size_t i = 0; i < n; ++i) {
    pilot = play(pilot, duty[i] * sign, tm.hysteresis);  // in the direction's own sign
    target[i] = pilot > dz ? std::min((pilot - dz) / (1.0 - dz), 1.0) : 0.0;
  }
  std::size_t at = 0;               // the sample interval the delayed time lies in (it only moves forward)
  auto target_at = [&](double t) {  // the target the spool saw at time t (0 before the data)
    if (t < t_s[0]) return 0.0;
    while (at + 1 < n && t_s[at + 1] <= t) ++at;
    return target[at];
  };
  constexpr double kH = 1e-3;
  const double a = 1.0 - std::exp(-kH / std::max(tm.lag_s, 1e-4));
  double spool = 0.0, t = t_s[0];
  double y = 0.0, dy = 0.0;  // the load's mode: normalised speed and its rate
  const bool mode = std::isfinite(wn_rad_s) && wn_rad_s > 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    while (t + 0.5 * kH < t_s[i]) {
      spool += (target_at(t + 0.5 * kH - tm.dead_time_s) - spool) * a;
      if (mode) {  // semi-implicit Euler: stable for wn h << 1 (wn <= 150 rad/s, h = 1 ms)
        const double u = std::pow(std::max(spool, 0.0), exponent);
        dy += kH * wn_rad_s * wn_rad_s * (u - y) - kH * 2.0 * zeta * wn_rad_s * dy;
        y += kH * dy;
      }
      t += kH;
    }
    const double wm = std::abs(model.omega_m(theta[i], sign));
    out[i] =
        sign * gain * (std::isfinite(wm) ? wm : 0.0) * (mode ? y : std::pow(std::max(spool, 0.0), exponent));
  }
  return out;
}

std::string TimingRun::describe() const {
  std::string s = std::string(kJointNames[joint]) + (steps > 0 ? " staircase " : " step ") + fmt(duty, 2);
  if (steps > 0) s += (duty > 0 ? " .. " : " .. -") + fmt(std::abs(duty) + steps * step_duty, 2);
  return s + " (posture " + std::to_string(posture + 1) + ")";
}

// ---- the data file ------------------------------------------------------------------------------

std::string to_csv(const TimingData& data) {
  std::ostringstream o;
  o << "format,exc-valve-timing,1\n";
  for (std::size_t i = 0; i < kNumColumns; ++i) o << kColumns[i] << (i + 1 < kNumColumns ? ',' : '\n');
  o << std::setprecision(10);
  for (const TimingSample& s : data.samples) {
    std::array<char, 32> t{};
    o.write(t.data(), std::to_chars(t.data(), t.data() + t.size(), s.t_s).ptr - t.data());
    for (double v : s.phi) o << ',' << v;
    for (double v : s.duty) o << ',' << v;
    o << ',' << s.run << ',' << (s.fault ? 1 : 0) << '\n';
  }
  return o.str();
}

TimingData parse_timing_data(const CsvFile& f) {
  expect_format(f, "exc-valve-timing", 1);
  if (f.rows.size() < 2) throw DataError(f.label, f.last_line, 0, "no header line after the format line");
  const CsvRow& h = f.rows[1];
  if (h.fields.size() != kNumColumns) throw DataError(f.label, h.line, 0, "header must have 10 columns");
  for (std::size_t i = 0; i < kNumColumns; ++i)
    if (h.fields[i].text != kColumns[i])
      throw DataError(f.label, h.line, h.fields[i].column, std::string("column must be ") + kColumns[i]);
  TimingData d;
  d.label = f.label;
  d.sha256_hex = f.sha256_hex;
  for (std::size_t r = 2; r < f.rows.size(); ++r) {
    const CsvRow& row = f.rows[r];
    if (row.fields.size() != kNumColumns) throw DataError(f.label, row.line, 0, "must have 10 fields");
    TimingSample s;
    s.t_s = field_real(f, row, 0, "t_s");
    for (std::size_t i = 0; i < 4; ++i) s.phi[i] = field_real(f, row, 1 + i, kColumns[1 + i]);
    for (std::size_t i = 0; i < 3; ++i) {
      s.duty[i] = field_real(f, row, 5 + i, kColumns[5 + i]);
      if (std::abs(s.duty[i]) > 1.0)
        throw DataError(f.label, row.line, row.fields[5 + i].column, "|duty| must be <= 1");
    }
    const double run = field_real(f, row, 8, "run"), fault = field_real(f, row, 9, "fault");
    if (run < 0 || run != std::floor(run) || run > 1e6)
      throw DataError(f.label, row.line, row.fields[8].column, "run must be a whole number >= 0");
    if (fault != 0.0 && fault != 1.0)
      throw DataError(f.label, row.line, row.fields[9].column, "fault must be 0 or 1");
    s.run = static_cast<int>(run);
    s.fault = fault != 0.0;
    if (!d.samples.empty() && !(s.t_s > d.samples.back().t_s))
      throw DataError(f.label, row.line, row.fields[0].column, "t_s must increase");
    d.samples.push_back(s);
  }
  if (d.samples.empty()) throw DataError(f.label, f.last_line, 0, "no samples");
  return d;
}

TimingData load_timing_data(const std::filesystem::path& file) {
  return parse_timing_data(read_csv(file));
}

std::vector<int> timing_runs_in(const TimingData& data) {
  std::vector<int> out;
  for (const TimingSample& s : data.samples)
    if (s.run > 0 && std::find(out.begin(), out.end(), s.run) == out.end()) out.push_back(s.run);
  return out;
}

TimingData append_timing(const TimingData& resumed, const TimingData& more) {
  TimingData out = resumed;
  double shift = 0.0;
  if (!resumed.samples.empty() && !more.samples.empty() &&
      more.samples.front().t_s <= resumed.samples.back().t_s)
    shift = resumed.samples.back().t_s - more.samples.front().t_s + 1.0;
  for (TimingSample s : more.samples) {
    s.t_s += shift;
    out.samples.push_back(s);
  }
  return out;
}

// ---- the fit ------------------------------------------------------------------------------------

namespace {

using Excitations = std::array<std::array<std::vector<Excitation>, 2>, 3>;

// The Nelder-Mead steps of the eight parameters (Params order).
constexpr ParamArray kScale{0.02, 0.04, 0.03, 0.02, 0.2, 0.2, 8.0, 0.2};

// The excitations by joint and direction: each run's samples, from lead_s before its first non-zero
// duty to its end (a faulted or short run is skipped: the collect repeats an interrupted run).
Excitations collect_excitations(const TimingData& data, const core::MachineConfig& machine,
                                const TimingFitOptions& o) {
  const auto& s = data.samples;
  Excitations ex;
  for (const int run : timing_runs_in(data)) {
    std::vector<std::size_t> idx;
    bool faulted = false;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s[i].run == run) {
        idx.push_back(i);
        faulted = faulted || s[i].fault;
      }
    if (faulted || idx.size() < 10) continue;  // the collect repeats an interrupted run
    int joint = -1;
    double sign = 0.0;
    for (const std::size_t i : idx)
      for (int j = 0; j < 3; ++j)
        if (s[i].duty[static_cast<std::size_t>(j)] != 0.0 && joint < 0) {
          joint = j;
          sign = s[i].duty[static_cast<std::size_t>(j)] > 0 ? 1.0 : -1.0;
        }
    if (joint < 0) continue;
    const auto ju = static_cast<std::size_t>(joint);
    // Lead-in: the samples just before the run (at rest, neutral) belong to the response.
    std::size_t first = idx.front();
    while (first > 0 && s[idx.front()].t_s - s[first - 1].t_s <= o.lead_s && s[first - 1].run == 0 &&
           !s[first - 1].fault)
      --first;
    Excitation e;
    e.run = run;
    std::vector<double> levels;
    for (std::size_t i = first; i <= idx.back(); ++i) {
      core::SensorAngles phi(s[i].phi[0], s[i].phi[1], s[i].phi[2], s[i].phi[3]);
      const core::JointVector th = core::joint_angles_from_sensors(machine.arm, phi);
      const double d = s[i].duty[ju];
      if (d * sign < 0.0) break;  // only one direction per run
      e.t.push_back(s[i].t_s);
      e.duty.push_back(d);
      e.theta.push_back(th[joint]);
      if (e.t.size() == 1)
        for (Eigen::Index k = 0; k < 3; ++k) e.start_theta[static_cast<std::size_t>(k)] = th[k];
      if (d != 0.0 && std::find(levels.begin(), levels.end(), d) == levels.end()) levels.push_back(d);
    }
    if (levels.empty()) continue;
    e.staircase = levels.size() > 2;
    e.first_duty = levels.front();
    e.peak_duty = *std::max_element(levels.begin(), levels.end(),
                                    [](double a, double b) { return std::abs(a) < std::abs(b); });
    e.speed = windowed(e.t, e.theta, o.window_samples);
    ex[ju][sign > 0 ? 0 : 1].push_back(std::move(e));
  }
  return ex;
}

// Refuses (DataError) a direction's excitations that cannot place its parameters: a step from rest
// and a staircase through the dead zone are both needed, and every staircase must start still
// and end moving, else its edges lie outside it.
void check_excitations(const TimingData& data, const std::string& what, const std::vector<Excitation>& list,
                       const core::JointModel& model, std::size_t ju, double sign) {
  const bool have_step =
      std::any_of(list.begin(), list.end(), [](const Excitation& e) { return !e.staircase; });
  const bool have_stair =
      std::any_of(list.begin(), list.end(), [](const Excitation& e) { return e.staircase; });
  if (!have_step)
    throw DataError(data.label, 0, 0, what + ": no duty step from rest (dead time and lag need one)");
  if (!have_stair)
    throw DataError(data.label, 0, 0,
                    what + ": no staircase through the dead zone (edge and hysteresis need one)");
  for (const Excitation& e : list) {
    if (!e.staircase) continue;
    // Net travel over the first level (ringing left from before averages out), and the peak.
    double peak = 0.0, first_t0 = 0.0, first_t1 = 0.0, first_th0 = 0.0, first_th1 = 0.0;
    bool in_first = false, first_done = false;
    for (std::size_t i = 0; i < e.t.size(); ++i) {
      if (std::isfinite(e.speed[i])) peak = std::max(peak, e.speed[i] * sign);
      if (first_done) continue;
      if (e.duty[i] == e.first_duty) {
        if (!in_first) {
          in_first = true;
          first_t0 = e.t[i];
          first_th0 = e.theta[i];
        }
        first_t1 = e.t[i];
        first_th1 = e.theta[i];
      } else if (in_first) {
        first_done = true;
      }
    }
    const double first_level_speed =
        first_t1 > first_t0 ? std::abs(first_th1 - first_th0) / (first_t1 - first_t0) : 0.0;
    const int nfirst = first_t1 > first_t0 ? 1 : 0;
    const double still = 0.004 + 0.02 * std::abs(model.omega_m(e.start_theta[ju], sign));
    if (peak < 2.0 * still)
      throw DataError(data.label, 0, 0,
                      what + ": no motion in the staircase of run " + std::to_string(e.run) +
                          " (up to |duty| " + fmt(std::abs(e.peak_duty), 2) +
                          "): the dead zone lies above it; fit the joint model first (its dead zone places "
                          "the staircase)");
    if (nfirst > 0 && first_level_speed > still)
      throw DataError(data.label, 0, 0,
                      what + ": the joint moves at the staircase's first level (|duty| " +
                          fmt(std::abs(e.first_duty), 2) + ", run " + std::to_string(e.run) +
                          "): the dead zone lies below it");
  }
}

// The valve model's parameters of one direction (d 0 positive, 1 negative) by least squares on
// the windowed speed: a multi-start over all excitations, with and without the load's mode, then
// each parameter from the excitations that show it.
Params fit_valve_params(const core::JointModel& model, int d, double sign,
                        const std::vector<Excitation>& list, const TimingFitOptions& o) {
  // Starting values: the joint model's dead zone is where a steady command starts to move
  // (the rising edge, deadzone + hysteresis/2); the gain makes p_ref give omega_m.
  const core::JointDirectionModel& dm = d == 0 ? model.positive : model.negative;
  const double h0 = 0.04;
  const double dz0 = std::clamp(dm.deadzone - 0.5 * h0, 0.02, 0.7);
  const double open_ref = std::max((model.p_ref - h0 / 2 - dz0) / (1.0 - dz0), 0.05);
  auto cost = [&](const Params& p) { return sum_sq(p, model, sign, list, o.window_samples); };
  // First the valve alone (no load mode), then with the mode; the mode is kept only when the
  // data demand it: the residual falls by more than mode_gain (a ringing boom), else it would
  // trade against the dead time within the noise.
  auto fit_from = [&](bool mode) {
    Params b{};
    double bc = std::numeric_limits<double>::infinity();
    std::vector<int> free{0, 1, 2, 3, 4, 5};
    if (mode) free = {0, 1, 2, 3, 4, 5, 6, 7};
    for (const double td0 : {0.04, 0.1}) {
      for (const double n0 : {1.0, 1.5}) {
        Params p0{td0, 0.08, dz0, h0, 1.0 / std::pow(open_ref, n0), n0, mode ? 25.0 : 0.0, 0.3};
        // The gain first (it kScales everything), then all of them, twice from the best so far.
        p0 = nelder_mead(cost, p0, {4}, kScale, 60);
        Params p = nelder_mead(cost, p0, free, kScale, 400);
        p = nelder_mead(cost, p, free, kScale, 300);
        const double c = cost(p);
        if (c < bc) {
          bc = c;
          b = p;
        }
      }
    }
    return std::pair<Params, double>(b, bc);
  };
  auto [best, best_cost] = fit_from(false);
  const auto [with_mode, mode_cost] = fit_from(true);
  if (mode_cost < (1.0 - o.mode_gain) * (1.0 - o.mode_gain) * best_cost) {
    best = with_mode;
    best_cost = mode_cost;
  }
  // Then each parameter from the excitation that shows it: the staircases are quasi-static (the
  // pump already holds the load at every level), so they alone place the edge, the hysteresis and
  // the metering curve; the steps from rest alone give the dead time and lag (and the gain at the
  // large openings). Fitted jointly, a step whose rise is slower than one lag (the boom: its supply
  // builds from standby beyond the holding pressure first) is matched by a lower edge and a
  // steeper curve, which the staircases barely weigh against: a dead zone far below the truth.
  std::vector<Excitation> stairs, steps;
  for (const Excitation& e : list) (e.staircase ? stairs : steps).push_back(e);
  best = nelder_mead([&](const Params& p) { return sum_sq(p, model, sign, stairs, o.window_samples); }, best,
                     {2, 3, 4, 5}, kScale, 400);
  best = nelder_mead([&](const Params& p) { return sum_sq(p, model, sign, steps, o.window_samples); }, best,
                     {0, 1, 4}, kScale, 400);
  return best;
}

// The fit of one direction and its figures: the residual against the signal (refused when the
// model does not explain the data) and the edge per staircase. Adds the squared residual and its
// sample count to sq and n.
void fit_direction_timing(const TimingData& data, const TimingFitOptions& o, const core::JointModel& model,
                          int d, const std::string& what, const std::vector<Excitation>& list,
                          DirectionTimingFit& f, double& total_sq, std::size_t& total_n) {
  const double sign = d == 0 ? 1.0 : -1.0;
  const Params best = fit_valve_params(model, d, sign, list, o);
  std::size_t n = 0;
  const double sq = sum_sq(best, model, sign, list, o.window_samples, &n);
  double signal = 0.0;
  std::size_t ns = 0;
  for (const Excitation& e : list)
    for (const double v : e.speed)
      if (std::isfinite(v)) {
        signal += v * v;
        ++ns;
      }
  f.rms_rad_s = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : 0.0;
  f.signal_rms_rad_s = ns > 0 ? std::sqrt(signal / static_cast<double>(ns)) : 0.0;
  if (!(f.rms_rad_s <= o.max_rms_fraction * f.signal_rms_rad_s))
    throw DataError(data.label, 0, 0,
                    what + ": the valve model does not explain the data (residual RMS " +
                        fmt(f.rms_rad_s, 4) + " rad/s against a signal of " + fmt(f.signal_rms_rad_s, 4) +
                        " rad/s)");
  // The edge per staircase (posture, load), the rest held: how far it moves.
  for (const Excitation& e : list) {
    if (!e.staircase) continue;
    const std::vector<Excitation> one{e};
    const Params pe =
        nelder_mead([&](const Params& p) { return sum_sq(p, model, sign, one, o.window_samples); }, best,
                    {2, 3, 4}, kScale, 200);
    f.edge_by_staircase.push_back(pe.deadzone);
    std::string pose = "theta";
    for (const double t : e.start_theta) pose += " " + fmt(t, 2);
    f.staircase_postures.push_back(pose + " rad");
  }
  const auto [lo, hi] = std::minmax_element(f.edge_by_staircase.begin(), f.edge_by_staircase.end());
  f.fitted = true;
  f.timing.dead_time_s = best.dead_time_s;
  f.timing.lag_s = best.lag_s;
  f.timing.hysteresis = best.hysteresis;
  f.timing.deadzone = best.deadzone;
  f.timing.deadzone_span = *hi - *lo;
  f.gain = best.gain;
  f.exponent = best.exponent;
  f.load_wn_rad_s = best.wn_rad_s;
  f.load_zeta = best.zeta;
  f.excitations = static_cast<int>(list.size());
  total_sq += sq;
  total_n += n;
}

}  // namespace

ValveTimingFit fit_valve_timing(const TimingData& data, const core::MachineConfig& machine,
                                const TimingFitOptions& o) {
  ValveTimingFit fit;
  const auto& s = data.samples;
  for (std::size_t i = 1; i < s.size(); ++i)
    for (std::size_t j = 0; j < 3; ++j)
      if (s[i].duty[j] != 0.0) fit.seconds_of_motion[j] += s[i].t_s - s[i - 1].t_s;
  const Excitations ex = collect_excitations(data, machine, o);
  bool any = false;
  double total_sq = 0.0;
  std::size_t total_n = 0;
  for (int j = 0; j < 3; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const core::JointModel& model = machine.joint_model[ju];
    for (int d = 0; d < 2; ++d) {
      auto& list = ex[ju][static_cast<std::size_t>(d)];
      if (list.empty()) continue;
      any = true;
      const double sign = d == 0 ? 1.0 : -1.0;
      const std::string what = std::string(kJointNames[j]) + " " + kDirNames[d];
      check_excitations(data, what, list, model, ju, sign);
      fit_direction_timing(data, o, model, d, what, list, fit.joints[ju][static_cast<std::size_t>(d)],
                           total_sq, total_n);
    }
  }
  if (!any)
    throw DataError(data.label, 0, 0, "no excitation of any joint (the data holds no collect-timing run)");
  fit.rms_rad_s = total_n > 0 ? std::sqrt(total_sq / static_cast<double>(total_n)) : 0.0;
  return fit;
}

core::MachineConfig apply_valve_timing(const core::MachineConfig& machine, const ValveTimingFit& fit,
                                       const std::string& sha256_hex, const std::string& date) {
  core::MachineConfig m = machine;
  for (std::size_t j = 0; j < 3; ++j) {
    core::ValveTimingConfig& v = m.velocity_estimate.valve[j];
    const DirectionTimingFit& p = fit.joints[j][0];
    const DirectionTimingFit& n = fit.joints[j][1];
    if (p.fitted) v.positive = p.timing;
    if (n.fitted) v.negative = n.timing;
    // The joint-level dead_time_s / lag_s (what the Kalman estimate, the spool lead and the limits'
    // stop model read) are left as they are: the identified dead time includes the loop's sensing
    // and transport delay, which the estimate models on its own, and on ze205e the identified pair
    // in their place made the estimate and the FF-PID slightly worse (exc-bench estimator: omega
    // RMS 0.0609 -> 0.0619 rad/s; velocity: stick periodic 0.0145 -> 0.0183 rad/s). The gains are
    // to be derived from the per-direction values.
  }
  m.provenance.date = date;
  note_calibration(m, "valve timing identified", date);
  core::SectionProvenance& pv = m.provenance.valves;
  pv.date = date;
  pv.source = "exc-fit-joints fit-timing";
  pv.input_digest = "sha256:" + sha256_hex;
  pv.statistic = fit.rms_rad_s;
  pv.seconds_of_motion_s = fit.seconds_of_motion;
  pv.note.clear();
  m.provenance.source = "exc-fit-joints fit-timing";
  m.provenance.input_digest = "sha256:" + sha256_hex;
  core::validate_machine_config(m);
  return m;
}

nlohmann::json to_json(const ValveTimingFit& fit, const std::string& label, const std::string& sha256_hex) {
  nlohmann::json j;
  j["tool"] = "exc-fit-joints fit-timing";
  j["data"] = label;
  j["input_digest"] = "sha256:" + sha256_hex;
  j["fit_rms_rad_s"] = fit.rms_rad_s;
  for (std::size_t k = 0; k < 3; ++k) {
    j["seconds_of_motion_s"][kJointNames[k]] = fit.seconds_of_motion[k];
    for (std::size_t d = 0; d < 2; ++d) {
      const DirectionTimingFit& f = fit.joints[k][d];
      if (!f.fitted) continue;
      nlohmann::json& o = j["valves"][kJointNames[k]][kDirNames[d]];
      o["dead_time_s"] = f.timing.dead_time_s;
      o["lag_s"] = f.timing.lag_s;
      o["hysteresis"] = f.timing.hysteresis;
      o["deadzone"] = f.timing.deadzone;
      o["deadzone_span"] = f.timing.deadzone_span;
      o["gain"] = f.gain;
      o["exponent"] = f.exponent;
      o["load_wn_rad_s"] = f.load_wn_rad_s;
      o["load_zeta"] = f.load_zeta;
      o["rms_rad_s"] = f.rms_rad_s;
      o["signal_rms_rad_s"] = f.signal_rms_rad_s;
      o["excitations"] = f.excitations;
      o["edge_by_staircase"] = f.edge_by_staircase;
      o["staircase_postures"] = f.staircase_postures;
    }
  }
  return j;
}

std::string format_timing_report(const ValveTimingFit& fit) {
  std::ostringstream o;
  o << "valve timing (dead time: command frame -> first motion in the inclinometers)\n";
  o << "joint   dir       dead_time_s  lag_s  hysteresis  deadzone  span   rms_rad_s  (signal)\n";
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t d = 0; d < 2; ++d) {
      const DirectionTimingFit& f = fit.joints[k][d];
      if (!f.fitted) continue;
      o << std::left << std::setw(8) << kJointNames[k] << std::setw(10) << kDirNames[d] << std::right
        << std::setw(11) << fmt(f.timing.dead_time_s) << std::setw(7) << fmt(f.timing.lag_s) << std::setw(12)
        << fmt(f.timing.hysteresis) << std::setw(10) << fmt(f.timing.deadzone) << std::setw(7)
        << fmt(f.timing.deadzone_span) << std::setw(11) << fmt(f.rms_rad_s, 4) << "  ("
        << fmt(f.signal_rms_rad_s, 4) << ")\n";
    }
  o << "fit RMS over every excitation: " << fmt(fit.rms_rad_s, 4) << " rad/s\n";
  return o.str();
}

}  // namespace exc::calib
