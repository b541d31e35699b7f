// Ground-truth CSV log of the simulator (exc-sim --truth-csv, sweeps; read by plot_plant.py).
// One header line, then one row per Truth: SI units, angles in radians, time in seconds.
// Columns: t_s, theta1..3, omega1..3, stick_x, stick_z, tip_x, tip_z, bucket_angle, tip_depth,
// duty1..3, spool1..3, pa1..3, pb1..3, pump_pa, flow_share, plc_state, then the soil (docs/SOIL.md):
// soil_fx, soil_fz (force on the edge, N), surface_z (at the tip's x), load_kg, fill_m3,
// fill_fraction, soil_mass_kg, profile_x0, profile_dx, z0..z63 (the sampled surface, S0).
//
// Two ways to write it:
//   write_truth_csv_header/_row   synchronous stdio on a caller-owned FILE (offline tools).
//   TruthCsvWriter                for the plant's 1 kHz loop: push() copies the Truth into a
//                                 preallocated single-producer / single-consumer ring and returns
//                                 at once; a writer thread formats and writes the rows. When the
//                                 ring is full (the disk stalls) the row is dropped and counted,
//                                 never waited for. close() (or the destructor) drains the ring,
//                                 flushes and joins.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "exc/core/file_output.hpp"
#include "exc/sim/plant.hpp"

namespace exc::sim {

void write_truth_csv_header(std::FILE* f);
void write_truth_csv_row(std::FILE* f, const Truth& t);
/// The row of `t` (with its newline) into buf; returns its length (< size), or 0 if it does not fit.
std::size_t format_truth_csv_row(char* buf, std::size_t size, const Truth& t) noexcept;
/// The header line (with its newline).
const char* truth_csv_header() noexcept;

class TruthCsvWriter {
 public:
  /// Receives each formatted line (header first), on the writer thread. For tests and pipes.
  using Sink = std::function<void(const char* line, std::size_t n)>;

  /// Writes `path` with the one atomic save (exc/core/file_output.hpp): the rows go to a unique
  /// temporary beside it, which replaces `path` at close() (so a device, FIFO or directory named
  /// as the log is refused here, and a run that is killed leaves the previous file). Throws
  /// std::runtime_error (a FileOutputError) naming the file and the reason when it cannot.
  /// `capacity` rows are preallocated (rounded up to a power of two).
  explicit TruthCsvWriter(const std::string& path, std::size_t capacity = 16384);
  /// Writes through `sink` instead of a file.
  TruthCsvWriter(Sink sink, std::size_t capacity);
  ~TruthCsvWriter();
  TruthCsvWriter(const TruthCsvWriter&) = delete;
  TruthCsvWriter& operator=(const TruthCsvWriter&) = delete;

  /// Real-time safe (no allocation, lock or system call; one producer thread only): queues a
  /// copy of `t`. Returns false, and counts a drop, when the ring is full.
  bool push(const Truth& t) noexcept;
  /// Writes what is queued, flushes, stops the writer thread and puts the file in place.
  /// Idempotent; push() after close() drops. Returns false if a write or the close failed
  /// (error() says why).
  bool close();
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

  [[nodiscard]] std::uint64_t pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// Rows the writer has handed to the file or sink.
  [[nodiscard]] std::uint64_t written() const noexcept { return written_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::size_t capacity() const noexcept { return mask_ + 1; }

 private:
  void start(std::size_t capacity);
  void run() noexcept;
  void emit(const char* line, std::size_t n) noexcept;

  std::unique_ptr<core::AtomicOutputFile> out_;
  std::FILE* file_ = nullptr;  // out_'s stream
  std::string error_;
  Sink sink_;
  std::unique_ptr<Truth[]> ring_;
  std::size_t mask_ = 0;
  // head_: next slot the producer writes; tail_: next slot the writer reads. Each is written by
  // one side only; acquire/release pairs publish the slot contents.
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> closed_{false};
  std::atomic<std::uint64_t> pushed_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> written_{0};
  bool write_failed_ = false;  ///< writer thread only until joined
  std::thread thread_;
};

}  // namespace exc::sim
