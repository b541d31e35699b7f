#include "exc/sim/truth_csv.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace exc::sim {

const char* truth_csv_header() noexcept {
  return "t_s,theta1,theta2,theta3,omega1,omega2,omega3,stick_x,stick_z,tip_x,tip_z,bucket_angle,tip_depth,"
         "duty1,duty2,duty3,spool1,spool2,spool3,pa1,pa2,pa3,pb1,pb2,pb3,pump_pa,flow_share,plc_state,"
         "soil_fx,soil_fz,surface_z,load_kg,fill_m3,fill_fraction,soil_mass_kg,profile_x0,profile_dx,"
         "z0,z1,z2,z3,z4,z5,z6,z7,z8,z9,z10,z11,z12,z13,z14,z15,z16,z17,z18,z19,z20,z21,z22,z23,z24,z25,z26,"
         "z27,z28,z29,z30,z31,z32,z33,z34,z35,z36,z37,z38,z39,z40,z41,z42,z43,z44,z45,z46,z47,z48,z49,z50,"
         "z51,"
         "z52,z53,z54,z55,z56,z57,z58,z59,z60,z61,z62,z63\n";
}

void write_truth_csv_header(std::FILE* f) {
  std::fputs(truth_csv_header(), f);
}

std::size_t format_truth_csv_row(char* buf, std::size_t size, const Truth& t) noexcept {
  std::size_t n = 0;
  bool ok = true;
  const auto put = [&](const char* fmt, auto... v) {
    if (!ok) return;
    const int k = std::snprintf(buf + n, size - n, fmt, v...);
    if (k < 0 || static_cast<std::size_t>(k) >= size - n) {
      ok = false;
      return;
    }
    n += static_cast<std::size_t>(k);
  };
  put("%.4f", static_cast<double>(t.time_ns) * 1e-9);
  for (double v : t.theta_rad) put(",%.6f", v);
  for (double v : t.omega_rad_s) put(",%.6f", v);
  put(",%.5f,%.5f,%.5f,%.5f,%.6f,%.5f", t.stick_end_m[0], t.stick_end_m[1], t.tip_m[0], t.tip_m[1],
      t.bucket_angle_rad, t.tip_depth_m);
  for (double v : t.duty) put(",%.4f", v);
  for (double v : t.spool) put(",%.4f", v);
  for (double v : t.p_a_pa) put(",%.0f", v);
  for (double v : t.p_b_pa) put(",%.0f", v);
  put(",%.0f,%.4f,%u", t.pump_pressure_pa, t.flow_share, static_cast<unsigned>(t.plc_state));
  put(",%.1f,%.1f,%.5f,%.2f,%.5f,%.5f,%.3f,%.4f,%.6f", t.soil_force_n[0], t.soil_force_n[1],
      t.soil_surface_z_m, t.bucket_load_kg, t.bucket_fill_m3, t.bucket_fill_fraction, t.soil_mass_kg,
      t.soil_profile_x0_m, t.soil_profile_dx_m);
  for (double v : t.soil_profile_z_m) put(",%.4f", v);
  put("%s", "\n");
  return ok ? n : 0;
}

void write_truth_csv_row(std::FILE* f, const Truth& t) {
  char buf[4096];
  const std::size_t n = format_truth_csv_row(buf, sizeof buf, t);
  if (n > 0) std::fwrite(buf, 1, n, f);
}

// ---- TruthCsvWriter -------------------------------------------------------------------------
TruthCsvWriter::TruthCsvWriter(const std::string& path, std::size_t capacity) {
  out_ = std::make_unique<core::AtomicOutputFile>(path);
  file_ = out_->stream();
  start(capacity);
}

TruthCsvWriter::TruthCsvWriter(Sink sink, std::size_t capacity) : sink_(std::move(sink)) {
  start(capacity);
}

TruthCsvWriter::~TruthCsvWriter() {
  (void)close();
}

void TruthCsvWriter::start(std::size_t capacity) {
  std::size_t c = 2;
  while (c < capacity) c <<= 1;
  ring_ = std::make_unique<Truth[]>(c);  // all allocation happens here, before the loop runs
  mask_ = c - 1;
  thread_ = std::thread([this] { run(); });
}

bool TruthCsvWriter::push(const Truth& t) noexcept {
  pushed_.fetch_add(1, std::memory_order_relaxed);
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (closed_.load(std::memory_order_relaxed) || head - tail_.load(std::memory_order_acquire) > mask_) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  ring_[head & mask_] = t;
  head_.store(head + 1, std::memory_order_release);
  return true;
}

void TruthCsvWriter::emit(const char* line, std::size_t n) noexcept {
  if (sink_) {
    try {
      sink_(line, n);
    } catch (...) {
      write_failed_ = true;
    }
  } else if (std::fwrite(line, 1, n, file_) != n) {
    write_failed_ = true;
  }
}

void TruthCsvWriter::run() noexcept {
  const char* header = truth_csv_header();
  emit(header, std::strlen(header));
  char buf[4096];
  for (;;) {
    // Read stop before the ring: a row pushed before stop was set is then always seen below.
    const bool stopping = stop_.load(std::memory_order_acquire);
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    while (tail != head) {
      const std::size_t n = format_truth_csv_row(buf, sizeof buf, ring_[tail & mask_]);
      // The slot is formatted: give it back before the (possibly slow) write.
      tail_.store(++tail, std::memory_order_release);
      if (n > 0) emit(buf, n);
      written_.fetch_add(1, std::memory_order_relaxed);
    }
    if (stopping) break;
    // Polling, not a condition variable: the producer must never take a lock or make a system
    // call to wake us. 2 ms of latency in a log file is nothing.
    if (file_ != nullptr) std::fflush(file_);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

bool TruthCsvWriter::close() {
  if (closed_.exchange(true)) return !write_failed_;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (out_ != nullptr) {
    file_ = nullptr;
    if (write_failed_) {
      error_ = "a write to the temporary file failed; " + out_->target().string() + " not replaced";
      out_.reset();  // removes the temporary
    } else {
      try {
        out_->commit();
      } catch (const core::FileOutputError& e) {
        write_failed_ = true;
        error_ = e.what();
      }
    }
  }
  return !write_failed_;
}

}  // namespace exc::sim
