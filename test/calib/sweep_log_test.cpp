// EXC_STATE samples -> exc-fit-joints rows, and the lcm-logger reader: logs written by liblcm's
// own LogFile writer (the format lcm-logger writes; the recorded-over-udpm case is
// test/calib/sweep_log_udpm_test.sh), truncated, foreign and corrupt files with FILE:EVENT errors.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "exc/arm_state_t.hpp"
#include "exc/calib/joint_data.hpp"
#include "exc/task_status_t.hpp"

namespace exc::calib {
namespace {

namespace fs = std::filesystem;

fs::path temp(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("exc_sweep_log_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// One cycle of a daemon's EXC_STATE: a stick sweep at `duty` moves theta by omega * 10 ms.
exc::arm_state_t state(std::int64_t seq, std::int8_t mode, double duty, double theta,
                       std::int32_t fault = 0) {
  exc::arm_state_t m{};
  m.time_ns = seq * 10'000'000;
  m.seq = seq;
  m.theta[0] = 0.1;
  m.theta[1] = theta;
  m.theta[2] = 0.8;
  m.omega[1] = duty * 0.9;
  m.duty[1] = duty;
  m.mode = mode;
  m.fault_code = fault;
  m.fault_text = fault != 0 ? "sensor stale" : "";
  return m;
}

// n cycles of teleop (mode 1), a sweep of `run` cycles at duty, then teleop again.
std::vector<exc::arm_state_t> session(int run, double duty, std::int32_t end_fault = 0) {
  std::vector<exc::arm_state_t> v;
  std::int64_t seq = 1;
  double th = 1.2;
  for (int i = 0; i < 20; ++i) v.push_back(state(seq++, 1, 0.3, th += 0.001));  // teleop, moving
  for (int i = 0; i < run; ++i) v.push_back(state(seq++, 6, duty, th += duty * 0.009));
  for (int i = 0; i < 20; ++i)
    v.push_back(end_fault != 0 ? state(seq++, 7, 0.0, th, end_fault) : state(seq++, 1, 0.0, th));
  return v;
}

void write_log(const fs::path& file, const std::vector<exc::arm_state_t>& states,
               bool with_other_channel = true) {
  fs::remove(file);
  lcm::LogFile log(file.string(), "w");
  ASSERT_TRUE(log.good());
  std::vector<std::uint8_t> buf;
  std::int64_t n = 0;
  for (const exc::arm_state_t& s : states) {
    if (with_other_channel && s.seq % 10 == 0) {  // EXC_TASK_STATUS in between: skipped
      exc::task_status_t st{};
      st.message = "running";
      buf.resize(static_cast<std::size_t>(st.getEncodedSize()));
      st.encode(buf.data(), 0, static_cast<int>(buf.size()));
      lcm::LogEvent e{n++, s.time_ns / 1000, "EXC_TASK_STATUS", static_cast<std::int32_t>(buf.size()),
                      buf.data()};
      log.writeEvent(&e);
    }
    buf.resize(static_cast<std::size_t>(s.getEncodedSize()));
    s.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent e{n++, s.time_ns / 1000, "EXC_STATE", static_cast<std::int32_t>(buf.size()), buf.data()};
    log.writeEvent(&e);
  }
}

std::string bytes_of(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put(const fs::path& f, const std::string& b) {
  std::ofstream(f, std::ios::binary) << b;
}

std::string error_of(const fs::path& f) {
  try {
    (void)load_sweep_log(f);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(SweepLog, ReadsEveryStateAndSkipsOtherChannels) {
  const fs::path f = temp("good.lcmlog");
  const auto states = session(100, -0.5);
  write_log(f, states);
  std::string sha;
  const std::vector<StateSample> got = read_state_log(f, &sha);
  ASSERT_EQ(got.size(), states.size());
  EXPECT_EQ(sha.size(), 64u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].seq, states[i].seq);
    EXPECT_EQ(got[i].time_ns, states[i].time_ns);
    EXPECT_EQ(got[i].theta_rad[1], states[i].theta[1]);
    EXPECT_EQ(got[i].duty[1], states[i].duty[1]);
    EXPECT_EQ(got[i].mode, states[i].mode);
  }
  EXPECT_GT(got.back().source, static_cast<int>(states.size()));  // event ordinals count every channel
}

TEST(SweepLog, RowsKeepTheSweepsDutyAndZeroEverythingElse) {
  const fs::path f = temp("rows.lcmlog");
  write_log(f, session(100, -0.5));
  const SweepData d = load_sweep_log(f);
  ASSERT_EQ(d.samples.size(), 140u);
  int swept = 0;
  for (std::size_t i = 0; i < d.samples.size(); ++i) {
    const SweepSample& s = d.samples[i];
    if (i >= 20 && i < 120) {
      EXPECT_EQ(s.duty[1], -0.5) << i;
      ++swept;
    } else {
      EXPECT_EQ(s.duty[1], 0.0) << i << ": teleop is not sweep data";
    }
    EXPECT_NEAR(s.t_s, static_cast<double>(i + 1) * 0.01, 1e-12);
  }
  EXPECT_EQ(swept, 100);
  // The same rows through the CSV format parse back (the CLI's other input).
  const SweepData again = parse_sweep_data(parse_csv(to_csv(d), "rows.csv"));
  EXPECT_EQ(again.samples.size(), d.samples.size());
}

TEST(SweepLog, RepeatedMessagesAreDroppedAndTimeMustIncrease) {
  std::vector<StateSample> s(3);
  for (int i = 0; i < 3; ++i) {
    s[static_cast<std::size_t>(i)].time_ns = i * 10'000'000;
    s[static_cast<std::size_t>(i)].seq = i;
    s[static_cast<std::size_t>(i)].mode = 6;
    s[static_cast<std::size_t>(i)].duty = {0.5, 0, 0};
    s[static_cast<std::size_t>(i)].source = i + 1;
  }
  s.push_back(s.back());  // the same message twice
  s.push_back(s.back());
  s.back().seq = 9;
  s.back().time_ns = 5'000'000;  // time back
  s.back().source = 5;
  try {
    (void)sweep_data_from_states(s, "live", "");
    FAIL() << "time going back accepted";
  } catch (const DataError& e) {
    EXPECT_STREQ(e.what(), "live:5: EXC_STATE time_ns does not increase (two daemons, or a log spliced)");
  }
  s.pop_back();
  EXPECT_EQ(sweep_data_from_states(s, "live", "").samples.size(), 3u);
  s[1].theta_rad[2] = NAN;
  EXPECT_THROW((void)sweep_data_from_states(s, "live", ""), DataError);
}

TEST(SweepLog, ASweepEndedByAFaultIsRefusedOrDroppedByRequest) {
  const fs::path f = temp("fault.lcmlog");
  write_log(f, session(80, 0.6, 2));
  const std::string e = error_of(f);
  EXPECT_NE(e.find(f.string() + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("sweep interrupted: sensor stale"), std::string::npos) << e;
  EXPECT_NE(e.find("machine file is left as it was"), std::string::npos) << e;
  // Dropped on request: then no complete sweep is left in this log.
  StateRowOptions o;
  o.drop_interrupted = true;
  StateRowReport r;
  try {
    (void)load_sweep_log(f, o, &r);
    FAIL();
  } catch (const DataError& err) {
    EXPECT_NE(std::string(err.what()).find("no complete calibration sweep"), std::string::npos) << err.what();
  }
  ASSERT_EQ(r.dropped.size(), 1u);
  EXPECT_NE(r.dropped[0].find("sensor stale"), std::string::npos);
}

TEST(SweepLog, BadFilesNameTheFileAndTheEvent) {
  const fs::path good = temp("src.lcmlog");
  write_log(good, session(50, 0.4), false);
  const std::string b = bytes_of(good);
  // Truncated in the middle of the last event.
  const fs::path cut = temp("cut.lcmlog");
  put(cut, b.substr(0, b.size() - 17));
  EXPECT_NE(error_of(cut).find(cut.string() + ":90: truncated event"), std::string::npos) << error_of(cut);
  // Cut inside an event header.
  const std::size_t event_size = b.size() / 90;
  put(cut, b.substr(0, 3 * event_size + 10));
  EXPECT_NE(error_of(cut).find(cut.string() + ":4: truncated event"), std::string::npos) << error_of(cut);
  // A foreign file.
  const fs::path csv = temp("foreign.lcmlog");
  put(csv, "format,exc-joint-sweeps,1\nt_s,theta1_rad\n");
  EXPECT_NE(error_of(csv).find(csv.string() + ":1: not an LCM log"), std::string::npos) << error_of(csv);
  // A corrupt sync word in the middle.
  std::string bad = b;
  bad[5 * event_size] = 0x00;
  put(csv, bad);
  EXPECT_NE(error_of(csv).find(csv.string() + ":6: bad sync word"), std::string::npos) << error_of(csv);
  // Another type on EXC_STATE (a task status).
  const fs::path other = temp("other_type.lcmlog");
  {
    fs::remove(other);
    lcm::LogFile log(other.string(), "w");
    exc::task_status_t st{};
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(st.getEncodedSize()));
    st.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent e{0, 0, "EXC_STATE", static_cast<std::int32_t>(buf.size()), buf.data()};
    log.writeEvent(&e);
  }
  EXPECT_NE(error_of(other).find(other.string() + ":1: EXC_STATE does not decode"), std::string::npos)
      << error_of(other);
  // Empty, missing, and a log without EXC_STATE.
  const fs::path empty = temp("empty.lcmlog");
  put(empty, "");
  EXPECT_EQ(error_of(empty), empty.string() + ": empty log file");
  // (The log is opened as every outside input now: the message names the reason.)
  EXPECT_EQ(error_of(temp("missing.lcmlog")),
            temp("missing.lcmlog").string() + ": cannot be read: No such file or directory");
  const fs::path none = temp("none.lcmlog");
  {
    fs::remove(none);
    lcm::LogFile log(none.string(), "w");
    std::uint8_t byte = 0;
    lcm::LogEvent e{0, 0, "EXC_TASK", 1, &byte};
    log.writeEvent(&e);
  }
  EXPECT_EQ(error_of(none), none.string() + ": no EXC_STATE event in 1 events");
}

}  // namespace
}  // namespace exc::calib
